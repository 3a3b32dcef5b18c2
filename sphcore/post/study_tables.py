"""The study's tables from every case's outputs: metrics (with the common-mask measures and
steadiness), metrics over time, the seed summary with intervals, and the verdicts."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from sphcore.post.claim_sample import runs_for_claims, select
from sphcore.post.config import PostConfig
from sphcore.post.fields import read_series
from sphcore.post.metrics import read_metrics, sort_cases
from sphcore.post.run_health import doubts
from sphcore.post.statistics import mean_interval, wilson_interval
from sphcore.post.study_measures import common_mask, lid_corner_mask, masked_rms, steadiness
from sphcore.post.tables import table_bool
from sphcore.post.verdicts import evaluate_per_scheme

COMMON = "common_rms_error_over_U"
COMMON_NO_CORNERS = "common_rms_error_no_lid_corners_over_U"
SUMMARY_METRICS = (COMMON, COMMON_NO_CORNERS, "rms_abs_error_over_U", "l1_abs_error_over_U",
                   "max_abs_error_over_U", "rms_vector_error_over_U", "profile_rms_error_over_U",
                   "profile_noise_over_U", "profile_noise_floor_over_U", "profile_bias_over_U")


def read_series_tables(paths: Iterable[str | Path]) -> pd.DataFrame:
    """metrics_over_time.csv of every case in one table, sorted like the cases."""
    frames = [pd.read_csv(p) for p in paths]
    if not frames:
        return pd.DataFrame()
    df = pd.concat(frames, ignore_index=True)
    return sort_cases(df).sort_values(["scheme", "case_id", "instant"], kind="stable",
                                      key=lambda c: c if c.name != "case_id" else c.map(
                                          {k: i for i, k in enumerate(dict.fromkeys(df[
                                              "case_id"]))})).reset_index(drop=True)


def add_common_mask_measures(series: pd.DataFrame, fields_paths: Sequence[str | Path],
                             cfg: PostConfig) -> tuple[pd.DataFrame, dict[str, float]]:
    """Add the RMS of e_abs over the common mask (the grid points valid in every complete
    case of the same scheme at every instant, so that every case of a scheme is judged on
    the same area, whatever other schemes the study runs) and over the same mask without the
    lid corners, per (case, instant). Returns the table and each scheme's common-mask share
    of the grid (docs/postprocessing.md, "The three masks" and "Every stored instant")."""
    grids = dict(read_series(path) for path in fields_paths)
    done = set(map(tuple, series.loc[series["status"] == "complete",
                                     ["scheme", "case_id"]].to_numpy()))
    rows, shares = [], {}
    for scheme in dict.fromkeys(s for s, _ in grids):
        valid = [g["valid"] for key, states in grids.items()
                 if key[0] == scheme and key in done for g in states]
        if not valid:
            shares[scheme] = math.nan
            continue
        mask = common_mask(valid)
        n = mask.shape[0]
        grid = (np.arange(n) + 0.5) / n
        no_corners = mask & lid_corner_mask(grid, cfg.corner_radius)
        shares[scheme] = float(mask.mean())
        for (s, case), states in grids.items():
            if s != scheme:
                continue
            for g in states:
                rows.append({"scheme": s, "case_id": case, "instant": int(g["instant"]),
                             COMMON: masked_rms(g["e_abs"], mask),
                             COMMON_NO_CORNERS: masked_rms(g["e_abs"], no_corners)})
    out = series.drop(columns=[c for c in (COMMON, COMMON_NO_CORNERS) if c in series])
    if not rows:
        return out.assign(**{COMMON: math.nan, COMMON_NO_CORNERS: math.nan}), shares
    extra = pd.DataFrame(rows)
    return out.merge(extra, on=["scheme", "case_id", "instant"], how="left"), shares


def final_metrics(metrics: pd.DataFrame, series: pd.DataFrame, cfg: PostConfig
                  ) -> pd.DataFrame:
    """The per-case table with the common-mask measures of the last instant and the
    steadiness columns (error and kinetic-energy change over the last third, steady;
    docs/postprocessing.md, "Steadiness")."""
    last = series.sort_values("instant").groupby(["scheme", "case_id"]).tail(1)
    keep = last[["scheme", "case_id", COMMON, COMMON_NO_CORNERS]]
    out = metrics.drop(columns=[c for c in (COMMON, COMMON_NO_CORNERS) if c in metrics])
    out = out.merge(keep, on=["scheme", "case_id"], how="left")
    ke = {(r.scheme, r.case_id): r.kinetic_energy_change_last_third
          for r in metrics.itertuples()} if "kinetic_energy_change_last_third" in metrics else {}
    steady = steadiness(series, ke, cfg.steady_tolerance).drop(
        columns="kinetic_energy_change_last_third")
    out = out.merge(steady, on=["scheme", "case_id"], how="left")
    return sort_cases(out)


def quoted_measure(column: str) -> bool:
    """An error, noise, floor or bias column (…_over_U, rms_rel_error): quoted as the claims'
    average; the health columns (max speed, kinetic energy, distances) are not."""
    return (column.endswith("_over_U") and column != "max_speed_over_U") \
        or column == "rms_rel_error"


def quoted_metrics(metrics: pd.DataFrame, series: pd.DataFrame, cfg: PostConfig
                   ) -> pd.DataFrame:
    """``metrics`` with every quoted measure (``quoted_measure``) replaced by its value in the
    claims' selection: the mean over each scheme's last ``claim_average_last`` stored
    instants, so that a number quoted anywhere is the one a verdict rests on
    (docs/postprocessing.md, "One value per quantity"). Health columns (max speed, kinetic
    energy, steadiness) stay those of the final state."""
    if series is None or series.empty:
        return metrics
    frames = []
    for _, sub in series.groupby("scheme", sort=False):
        sub = sub.assign(relaxed=sub["relaxed"].astype(bool), n=sub["n"].astype(int))
        instants = sorted(int(k) for k in sub["instant"].unique())[-cfg.claim_average_last:]
        # packed starts too: every run's quoted values follow the one convention
        frames.append(select(runs_for_claims(sub.drop(columns="start", errors="ignore")),
                             instants).table)
    averaged = pd.concat(frames, ignore_index=True)
    cols = [c for c in averaged.columns if quoted_measure(c) and c in metrics]
    keyed = averaged.set_index(["scheme", "case_id"])[cols]
    out = metrics.copy()
    key = pd.MultiIndex.from_arrays([out["scheme"].astype(str), out["case_id"].astype(str)])
    found = key.isin(keyed.index)
    for c in cols:
        values = keyed[c].reindex(key).to_numpy()
        out[c] = np.where(found, values, out[c].to_numpy())
    return out


def seed_summary(metrics: pd.DataFrame) -> pd.DataFrame:
    """Per (scheme, distribution, n, relaxed): runs, complete runs, the divergence rate with
    its 95 % Wilson interval, and for each summary metric the mean, sample std and 95 %
    bootstrap interval of the mean over the complete runs (NaN spread with one seed;
    docs/postprocessing.md, "Bootstrap interval of a mean" and "Wilson interval")."""
    keys = ["scheme", "distribution", "n", "relaxed"] + (["start"] if "start" in metrics else [])
    rows = []
    for group, sub in metrics.groupby(keys, sort=False):
        done = sub[sub["status"] == "complete"]
        div = wilson_interval(int((sub["status"] != "complete").sum()), len(sub))
        row = dict(zip(keys, group, strict=True), n_seeds=len(sub), n_complete=len(done),
                   divergence_rate=div.value, divergence_lo=div.lo, divergence_hi=div.hi)
        for m in SUMMARY_METRICS:
            if m not in done:
                continue
            iv = mean_interval(done[m])
            row[f"{m}_mean"] = iv.value
            row[f"{m}_std"] = float(done[m].std(ddof=1)) if len(done) > 1 else math.nan
            row[f"{m}_lo"], row[f"{m}_hi"] = iv.lo, iv.hi
        rows.append(row)
    return sort_cases(pd.DataFrame(rows).assign(seed=0)).drop(columns="seed")


def build_tables(metrics_paths: Sequence[str | Path], series_paths: Sequence[str | Path],
                 fields_paths: Sequence[str | Path], cfg: PostConfig,
                 viscous_ratio: Mapping[str, Mapping[int, float]] | None = None
                 ) -> dict[str, pd.DataFrame]:
    """Every table of the study: metrics, metrics_over_time, metrics_summary, claims,
    claim_parts, claims_over_time (results/tables/<name>.csv). ``viscous_ratio``: scheme ->
    n -> dt / viscous limit, for the run health behind the claims (run_health.doubts)."""
    metrics = read_metrics(metrics_paths)
    series = read_series_tables(series_paths)
    series, shares = add_common_mask_measures(series, fields_paths, cfg)
    metrics = final_metrics(metrics, series, cfg)
    metrics = metrics.assign(common_mask_share=metrics["scheme"].map(shares))
    artefacts = artefact_groups(metrics, viscous_ratio or {}, cfg)
    # each run says whether its case group is an artefact group (the figures mark those)
    metrics = metrics.assign(artefact=[
        (str(r.distribution), int(r.n), table_bool(r.relaxed)) in artefacts.get(str(r.scheme), ())
        for r in metrics.itertuples()])
    claims, parts, over_time = evaluate_per_scheme(series, cfg, artefacts)
    return {"metrics": metrics, "metrics_over_time": series,
            "metrics_summary": seed_summary(quoted_metrics(metrics, series, cfg)),
            "claims": claims,
            "claim_parts": parts, "claims_over_time": over_time}



def artefact_groups(metrics: pd.DataFrame, viscous_ratio: Mapping[str, Mapping[int, float]],
                    cfg: PostConfig) -> dict[str, frozenset]:
    """scheme -> the case groups whose runs cannot test a claim (run_health.doubts: a
    flaring particle, or dt above the viscous limit at that n)."""
    return {str(s): frozenset(doubts(metrics, str(s), viscous_ratio.get(str(s), {}), cfg).groups)
            for s in dict.fromkeys(metrics["scheme"])}


def build_regime_tables(inputs: dict[str, Sequence[str | Path]],
                        regime_of: Callable[[str | Path], tuple[str, float]], cfg: PostConfig,
                        viscous_ratio: Mapping[str, Mapping[str, Mapping[int, float]]]
                        | None = None) -> tuple[dict[str, pd.DataFrame], pd.DataFrame]:
    """``build_tables`` for each regime of a study of several, stacked in regime order with
    regime and reynolds columns after the scheme (and the profiles table likewise).

    ``inputs``: the per-case paths ("metrics", "series", "fields", "profiles"), in case order;
    ``regime_of(path)``: (regime name, Re) of the case a path belongs to. Each regime is a
    study of its own: its common mask, steadiness, seed summary and claims (docs/
    postprocessing.md, "Regimes"). ``viscous_ratio``: regime name -> as in build_tables."""
    from sphcore.post.tables import read_profiles

    names = list(dict.fromkeys(regime_of(p) for p in inputs["metrics"]))
    stacked: dict[str, list[pd.DataFrame]] = {}
    profiles = []
    for name, reynolds in names:
        mine = {k: [p for p in paths if regime_of(p)[0] == name] for k, paths in inputs.items()}
        tables = build_tables(mine["metrics"], mine["series"], mine["fields"], cfg,
                              (viscous_ratio or {}).get(name))
        for key, table in tables.items():
            stacked.setdefault(key, []).append(_with_regime(table, name, reynolds))
        profiles.append(_with_regime(read_profiles(mine["profiles"]), name, reynolds))
    out = {k: pd.concat(v, ignore_index=True) for k, v in stacked.items()}
    return out, pd.concat(profiles, ignore_index=True)


def _with_regime(table: pd.DataFrame, name: str, reynolds: float) -> pd.DataFrame:
    table = table.copy()
    at = list(table.columns).index("scheme") + 1 if "scheme" in table else 0
    table.insert(at, "regime", name)
    table.insert(at + 1, "reynolds", reynolds)
    return table
