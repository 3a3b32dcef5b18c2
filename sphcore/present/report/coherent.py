"""The random start's coherent error: where a layout's centreline error is mostly bias (a
large-scale flow error) rather than noise, how large it is at the fine resolution and how it
changes over the run, from the metrics over time (the bias section of the report)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import pandas as pd

from sphcore.post.claim_sample import NOISE
from sphcore.present.report.health import _num2
from sphcore.present.report.tables import LAYOUT_NAMES

BIAS = "profile_bias_over_U"
# a layout's centreline error is "coherent" when its bias is this many times its noise
COHERENT_RATIO = 3.0


def bias_over_time(series: pd.DataFrame, scheme: str, distribution: str, n: int
                   ) -> pd.DataFrame:
    """Per stored instant: time [s], the mean bias and noise /U of the scheme's complete
    layout runs of ``distribution`` at ``n`` (mean over seeds)."""
    keep = series[(series["scheme"] == scheme) & (series["distribution"] == distribution)
                  & (series["n"] == n) & (series["start"] == "layout")
                  & (series["status"] == "complete")]
    return keep.groupby("instant").agg(t=("time_s", "mean"), bias=(BIAS, "mean"),
                                       noise=(NOISE, "mean")).reset_index()


def coherent_sentences(series: pd.DataFrame | None, schemes: Sequence[str], n: int,
                       average_last: int, distribution: str = "random") -> list[str]:
    """One sentence per scheme whose ``distribution`` start at ``n`` has a bias above
    COHERENT_RATIO times its noise, both the mean over the last ``average_last`` instants:
    the two values and the bias at the first, middle and last instant."""
    if series is None or series.empty or not {BIAS, NOISE, "start"} <= set(series.columns):
        return []
    out = []
    name = LAYOUT_NAMES.get(distribution, distribution)
    for s in schemes:
        g = bias_over_time(series, s, distribution, n)
        if len(g) < 3:
            continue
        tail = g.tail(average_last)
        bias, noise = float(tail["bias"].mean()), float(tail["noise"].mean())
        if not (math.isfinite(bias) and math.isfinite(noise)) or bias < COHERENT_RATIO * noise:
            continue
        picks = [g.iloc[0], g.iloc[len(g) // 2], g.iloc[-1]]
        f = _num2  # two significant digits each
        path = ", ".join(f"{f(p['bias'])} U at t = {p['t']:.3g} s" for p in picks)
        first, last = float(picks[0]["bias"]), float(picks[-1]["bias"])
        trend = ("it decays over the run" if last < 0.5 * first else
                 "it grows over the run" if last > 2.0 * first else
                 "it stays at one level over the run")
        out.append(f"Under {s} the {name} start's centreline error at {n}² is a coherent, "
                   f"large-scale error, not noise: its bias is {f(bias)} U against "
                   f"{f(noise)} U noise, and {trend} ({path}).")
    return out


def coherent_context(series: pd.DataFrame | None, schemes: Sequence[str], cfg: Any,
                     resolutions: Sequence[int]) -> dict[str, Any]:
    """The sentences at the claims' fine resolution (``claim_fine_n``, else the finest)."""
    ns = sorted(int(n) for n in resolutions)
    if not ns:
        return {"sentences": [], "n": None}
    n = cfg.claim_fine_n if cfg.claim_fine_n in ns else ns[-1]
    return {"sentences": coherent_sentences(series, schemes, n, cfg.claim_average_last),
            "n": n}
