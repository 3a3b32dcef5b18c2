"""The regimes of a study side by side: the layout effect over time and one row per scheme and
regime with the claims' verdicts, the effect as the claims quote it and how many runs are steady
(docs/postprocessing.md, "Regimes").

The layout effect at one instant is the random start's measure over the regular lattice's at
the same n and instant: the centreline noise (profile_noise_over_U) and the field error on the
common mask (common_rms_error_over_U); with several seeds the random side is their mean.
"""

from __future__ import annotations

import math

import pandas as pd

NOISE = "profile_noise_over_U"
ERROR = "common_rms_error_over_U"
EFFECT_N = (60, 80)  # the resolutions the regime table quotes (the two finest if absent)


def quoted_resolutions(effect: pd.DataFrame) -> tuple[int, ...]:
    """60^2 and 80^2 when the study has both, else its two finest resolutions."""
    ns = sorted({int(n) for n in effect["n"]})
    return EFFECT_N if set(EFFECT_N) <= set(ns) else tuple(ns[-2:])


def layout_effect_over_time(series: pd.DataFrame, length: float, lid_speed: float
                            ) -> pd.DataFrame:
    """Per regime, scheme, n and instant: time [s], t U/L, and the random/regular ratios of
    the noise and the field error (complete runs of the generated layouts only)."""
    keep = series[(series["start"] == "layout") & (series["status"] == "complete")]
    ids = ["regime", "reynolds", "scheme", "n", "instant"]
    rows = []
    for key, g in keep.groupby(ids, sort=False):
        reg = g[g["distribution"] == "regular"]
        ran = g[g["distribution"] == "random"]
        if reg.empty or ran.empty:
            continue
        t = float(g["time_s"].max())
        rows.append(dict(zip(ids, key, strict=True), time_s=t, t_U_over_L=t * lid_speed / length,
                         noise_ratio=_ratio(ran[NOISE].mean(), reg[NOISE].mean()),
                         error_ratio=_ratio(ran[ERROR].mean(), reg[ERROR].mean())))
    return pd.DataFrame(rows, columns=ids + ["time_s", "t_U_over_L", "noise_ratio",
                                             "error_ratio"])


def _ratio(num: float, den: float) -> float:
    return float(num / den) if den > 0 and math.isfinite(num) else math.nan


def _quoted_ratio(series: pd.DataFrame, n: int, col: str, average_last: int) -> float:
    """The random start's mean over the lattice's at n, each the mean over the complete runs
    and the last ``average_last`` stored instants: the claims' convention (docs/
    postprocessing.md, "One value per quantity")."""
    keep = series[(series["start"] == "layout") & (series["status"] == "complete")
                  & (series["n"] == n)]
    last = sorted(int(k) for k in keep["instant"].unique())[-average_last:]
    keep = keep[keep["instant"].isin(last)]
    per_run = keep.groupby(["distribution", "case_id"])[col].mean()

    def mean(dist: str) -> float:
        v = per_run.loc[dist] if dist in per_run.index.get_level_values(0) else pd.Series([])
        return float(v.mean()) if len(v) else math.nan

    return _ratio(mean("random"), mean("regular"))


def regime_table(claims: pd.DataFrame, metrics: pd.DataFrame, series: pd.DataFrame,
                 average_last: int) -> pd.DataFrame:
    """One row per regime and scheme: Re, end time [s], each claim's verdict and the count
    reproduced, the layout effect (random over regular) of the noise and the field error at
    60^2 and 80^2 as the claims quote it, the mean over the last ``average_last`` stored
    instants (columns noise_ratio_{n}, error_ratio_{n}), the runs that are steady at the end
    and those that diverged."""
    rows = []
    ns = quoted_resolutions(series[series["start"] == "layout"])
    for (regime, scheme), c in claims.groupby(["regime", "scheme"], sort=False):
        m = metrics[(metrics["regime"] == regime) & (metrics["scheme"] == scheme)]
        mine = series[(series["regime"] == regime) & (series["scheme"] == scheme)]
        row = {"regime": regime, "reynolds": float(c["reynolds"].iloc[0]), "scheme": scheme,
               "t_end_s": float(m["final_time_s"].max()) if len(m) else math.nan}
        for r in c.itertuples():
            row[f"claim_{r.claim_id}"] = r.verdict
        row["claims_reproduced"] = int((c["verdict"] == "reproduced").sum())
        row["claims"] = len(c)
        for n in ns:
            row[f"noise_ratio_{n}"] = _quoted_ratio(mine, n, NOISE, average_last)
            row[f"error_ratio_{n}"] = _quoted_ratio(mine, n, ERROR, average_last)
        done = m[m["status"] == "complete"]
        row["steady_runs"] = int(done["steady"].astype(str).str.lower().eq("true").sum())
        row["complete_runs"] = len(done)
        row["diverged_runs"] = int((m["status"] != "complete").sum())
        rows.append(row)
    return pd.DataFrame(rows)
