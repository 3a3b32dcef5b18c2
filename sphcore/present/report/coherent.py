"""The random start's coherent error: where a layout's centreline error is mostly bias (a
large-scale flow error) rather than noise, how large it is at the fine resolution, how it
changes over the run (metrics over time), and what the same start does with the lid at rest
(its pre-relaxation run), which tells the start's own flow from the lid-driven one (the bias
section of the report)."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from sphcore.files.runs import read_run
from sphcore.post.claim_sample import NOISE
from sphcore.post.metrics import rms_speed_over_U
from sphcore.present.report.formatting import PathLike
from sphcore.present.report.health import _num2
from sphcore.present.report.tables import LAYOUT_NAMES

BIAS = "profile_bias_over_U"
FIELD_ERROR = "rms_abs_error_over_U"
# a layout's centreline error is "coherent" when its bias is this many times its noise
COHERENT_RATIO = 3.0
# the start's own flow (lid at rest) accounts for the error when, at every instant compared,
# the two agree within this factor
OWN_FLOW_FACTOR = 2.0


def bias_over_time(series: pd.DataFrame, scheme: str, distribution: str, n: int,
                   seed: int | None = None) -> pd.DataFrame:
    """Per stored instant: time [s], the mean bias and noise /U (and field error) of the
    scheme's complete layout runs of ``distribution`` at ``n`` (mean over seeds, or the one
    ``seed``)."""
    keep = series[(series["scheme"] == scheme) & (series["distribution"] == distribution)
                  & (series["n"] == n) & (series["start"] == "layout")
                  & (series["status"] == "complete")]
    if seed is not None and "seed" in keep:
        keep = keep[keep["seed"] == seed]
    agg = {"t": ("time_s", "mean"), "bias": (BIAS, "mean"), "noise": (NOISE, "mean")}
    if FIELD_ERROR in keep:
        agg["error"] = (FIELD_ERROR, "mean")
    return keep.groupby("instant").agg(**agg).reset_index()


def rest_flow(path: PathLike) -> dict[str, Any] | None:
    """What a start does with the lid at rest, from its pre-relaxation run file (the scheme
    unchanged, lid speed 0): the history's time [s] and fluid RMS speed / U (U the sheared
    run's lid speed), the fluid density range / rho0 at the first step and the layout's seed.
    None when the file cannot be read or has no history."""
    try:
        run = read_run(path, snapshots=False)
        attrs, hist, params = run.attrs, run.history, run.params
        t = np.asarray(hist["time"], dtype=float)
        speed = rms_speed_over_U(hist["kinetic_energy"], float(attrs["particle_mass"]),
                                 int(attrs["n_fluid"]), float(params["lid_speed"]))
        rho0 = float(params["rho0"])
        rho = (float(hist["rho_min"][0]) / rho0, float(hist["rho_max"][0]) / rho0)
    except (OSError, ValueError, KeyError, TypeError, IndexError):
        return None
    if t.size == 0:
        return None
    return {"time": t, "speed": speed, "rho": rho, "seed": int(attrs["seed"])
            if "seed" in attrs else None}


def _rest_sentence(rest: Mapping[str, Any], picks: Sequence[pd.Series],
                   run: str = "this start's pre-relaxation run") -> tuple[str, bool]:
    """What the lid-at-rest run (named ``run``) says of the error at the instants ``picks``,
    and whether the error is the start's own flow."""
    f = _num2
    t, speed = rest["time"], rest["speed"]
    lo, hi = rest["rho"]
    density = (f"its density {lo:.3g} ρ0 everywhere at the first step" if hi - lo < 1e-9 else
               f"its density at the first step ranging from {lo:.2g} ρ0 to {hi:.2g} ρ0")
    if not np.any(speed > 0):
        return (f"With the lid at rest ({run}) the layout does not "
                f"move, {density}: a start at rest is an equilibrium of the scheme, so the "
                f"error is the lid-driven flow computed on the disordered layout."), False
    covered = [p for p in picks if p["t"] <= t[-1] * (1 + 1e-9)]
    if not covered or "error" not in covered[0]:
        return "", False
    own = [float(np.interp(p["t"], t, speed)) for p in covered]
    errs = [float(p["error"]) for p in covered]
    times = ", ".join(f"{p['t']:.3g}" for p in covered)
    moved = (f"With the lid at rest ({run}) the same layout moves by "
             f"itself, {density}: at t = {times} s its RMS speed is "
             f"{', '.join(f(o) for o in own)} U, against the sheared run's field error of "
             f"{', '.join(f(e) for e in errs)} U. ")
    agree = all(e > 0 and 1 / OWN_FLOW_FACTOR <= o / e <= OWN_FLOW_FACTOR
                for o, e in zip(own, errs, strict=True))
    if agree:
        return moved + ("The error is the start's own flow, set off by its density, not an "
                        "error of the lid-driven flow."), True
    return moved + "The start's own flow does not account for the error alone.", False


def coherent_sentences(series: pd.DataFrame | None, schemes: Sequence[str], n: int,
                       average_last: int, distribution: str = "random",
                       rest: Mapping[str, Mapping[str, Any]] | None = None) -> list[str]:
    """For each scheme whose ``distribution`` start at ``n`` has a bias above COHERENT_RATIO
    times its noise, both the mean over the last ``average_last`` instants: the two values and
    the bias at the first, middle and last instant, then, where ``rest`` has the scheme's
    lid-at-rest run of that start (``rest_flow``), what it says of the error."""
    return coherent_findings(series, schemes, n, average_last, distribution, rest)[0]


def coherent_findings(series: pd.DataFrame | None, schemes: Sequence[str], n: int,
                      average_last: int, distribution: str = "random",
                      rest: Mapping[str, Mapping[str, Any]] | None = None
                      ) -> tuple[list[str], list[str]]:
    """``coherent_sentences`` and the schemes whose error is the start's own flow."""
    if series is None or series.empty or not {BIAS, NOISE, "start"} <= set(series.columns):
        return [], []
    out, own = [], []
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
        text = (f"Under {s} the {name} start's centreline error at {n}² is a coherent, "
                f"large-scale error, not noise: its bias is {f(bias)} U against "
                f"{f(noise)} U noise, and {trend} ({path}).")
        if rest and s in rest:
            # the lid-at-rest run is one seed's: set it beside that seed's sheared run
            seed = rest[s].get("seed")
            seeds = series.loc[series["scheme"] == s, "seed"].nunique() if "seed" in series \
                else 1
            if seed is None or seeds <= 1:
                said, is_own = _rest_sentence(rest[s], picks)
            else:
                mine = bias_over_time(series, s, distribution, n, seed)
                at = [mine.iloc[k] for k in (0, len(mine) // 2, len(mine) - 1)] \
                    if len(mine) == len(g) else picks
                said, is_own = _rest_sentence(rest[s], at, f"the pre-relaxation run of seed "
                                              f"{seed}, beside that seed's sheared run")
            text = f"{text} {said}".rstrip()
            if is_own:
                own.append(s)
        out.append(text)
    return out, own


def start_relaxation(relax_files: Mapping[str, PathLike], scheme: str, distribution: str,
                     n: int) -> PathLike | None:
    """The relaxation file of a start among ``relax_files`` ("{scheme}/{case}": path): case
    "{distribution}_{n}_relaxed", or with seeds "{distribution}_{n}_s{seed}_relaxed", the
    lowest seed standing for the start; None when there is none."""
    found = {int(m.group(1) or 0): p for k, p in relax_files.items()
             if (m := re.fullmatch(rf"{re.escape(scheme)}/{distribution}_{n}(?:_s(\d+))?_relaxed",
                                   k))}
    return found[min(found)] if found else None


def coherent_context(series: pd.DataFrame | None, schemes: Sequence[str], cfg: Any,
                     resolutions: Sequence[int],
                     relax_files: Mapping[str, PathLike] | None = None,
                     distribution: str = "random") -> dict[str, Any]:
    """The sentences at the claims' fine resolution (``claim_fine_n``, else the finest), with
    the lid-at-rest runs among ``relax_files`` ("{scheme}/{case}": relax.h5) of that start."""
    ns = sorted(int(n) for n in resolutions)
    if not ns:
        return {"sentences": [], "n": None, "own_flow": []}
    n = cfg.claim_fine_n if cfg.claim_fine_n in ns else ns[-1]
    rest = {}
    for s in schemes:
        path = start_relaxation(relax_files or {}, s, distribution, n)
        flow = rest_flow(path) if path is not None else None
        if flow is not None:
            rest[s] = flow
    sentences, own = coherent_findings(series, schemes, n, cfg.claim_average_last,
                                       distribution, rest)
    return {"sentences": sentences, "n": n, "own_flow": own}
