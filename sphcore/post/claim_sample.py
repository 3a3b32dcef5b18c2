"""The runs a claim is judged on: one row per run of the metrics over time averaged over a
selection of stored instants (``select``), the case groups and their values, a noise's
measurement floor and the divergence rate (``Sample``; docs/postprocessing.md, "Instants and
measures" and "Bounds and untestable parts")."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pandas as pd

from sphcore.post.statistics import Interval, wilson_interval

NOISE = "profile_noise_over_U"
# the noise fit applied to the reference itself: a noise this close to it is not measured
NOISE_FLOOR = "profile_noise_floor_over_U"
CaseGroup = tuple[str, int, bool]  # (distribution, n, relaxed)


class Sample:
    """Per-run values of one time selection: ``table`` has one row per run with the id
    columns, status and the measure columns (already averaged over the selected instants)."""

    def __init__(self, table: pd.DataFrame, artefacts: frozenset[CaseGroup] = frozenset(),
                 floor_margin: float = 2.0) -> None:
        self.table = table
        self.artefacts = artefacts  # case groups whose runs cannot test a claim (run health)
        self.floor_margin = floor_margin
        self.complete = table[table["status"] == "complete"] if not table.empty else table
        # the claims ask for the same few case groups many times: split the tables once
        self._complete_groups = _groups(self.complete.set_index("seed", drop=False))
        self._groups = _groups(table)
        self._values: dict[tuple, pd.Series] = {}  # the claims ask for the same ones often
        self.present = set() if table.empty else \
            {(d, int(n)) for d, n in zip(table["distribution"], table["n"], strict=True)}

    def values(self, measure: str, dist: str, n: int, relaxed: bool = False) -> pd.Series:
        """The measure over seeds (indexed by seed) of the complete runs of one case group
        (one Series per request, kept: callers read it and must not modify it)."""
        key = (measure, dist, n, relaxed)
        if key not in self._values:
            t = self.complete
            if t.empty or measure not in t:
                return pd.Series(dtype=float)
            sel = self._complete_groups.get((dist, n, relaxed))
            if sel is None:
                sel = t.iloc[:0].set_index("seed")
            self._values[key] = sel[measure].astype(float)
        return self._values[key]

    def at_floor(self, measure: str, group: CaseGroup) -> bool:
        """The group's mean noise is within ``floor_margin`` times its mean noise floor: the
        fit's residual on the reference itself, so the value is an upper bound of the noise,
        not a measurement (docs/postprocessing.md, "Bounds and untestable parts")."""
        if measure != NOISE:
            return False
        noise = self.values(NOISE, *group)
        floor = self.values(NOISE_FLOOR, *group)
        if not len(noise) or not len(floor) or not math.isfinite(floor.mean()):
            return False
        return bool(noise.mean() <= self.floor_margin * floor.mean())

    def divergence(self, dist: str, n: int, relaxed: bool = False) -> Interval:
        """The share of diverged runs of a case group, with its Wilson interval
        (docs/postprocessing.md, "Wilson interval")."""
        sel = self._groups.get((dist, n, relaxed))
        if sel is None:
            return wilson_interval(0, 0)
        return wilson_interval(int((sel["status"].to_numpy() != "complete").sum()), len(sel))

    def seeds(self) -> int:
        return int(self.table["seed"].nunique()) if not self.table.empty else 0


def _groups(table: pd.DataFrame) -> dict[tuple, pd.DataFrame]:
    """The rows of each (distribution, n, relaxed) group, in table order."""
    if table.empty:
        return {}
    return {(d, n, bool(r)): g for (d, n, r), g in
            table.groupby(["distribution", "n", "relaxed"], sort=False)}


IDS = ["scheme", "case_id", "distribution", "n", "seed", "relaxed"]


def runs_for_claims(series: pd.DataFrame) -> pd.DataFrame:
    """The metrics over time as ``select`` reads them: packed starts left out (they are not
    part of the paper's claims), and a diverged run's status "complete" at every instant but
    its last stored one (that state is the one just before the blow-up), with ``last`` the
    run's last instant. Made once for all the selections of one evaluation."""
    if "start" in series:
        series = series[series["start"] != "packed"]
    last = series.groupby(IDS, sort=False)["instant"].transform("max")
    return series.assign(status=series["status"].where(
        (series["status"] == "complete") | (series["instant"] == last), "complete"), last=last)


def select(series: pd.DataFrame, instants: Sequence[int],
           artefacts: frozenset[CaseGroup] = frozenset(), floor_margin: float = 2.0) -> Sample:
    """One row per run: the measures averaged over the given instants (1 = first stored) of
    the metrics over time, or of ``runs_for_claims`` of them.

    A diverged run is an outcome at every instant from its last stored state on and a complete
    run before it; a run that diverged before the selected instants has no values there but
    still counts, as diverged (docs/postprocessing.md, "Instants and measures")."""
    if "last" not in series:
        series = runs_for_claims(series)
    sub = series[series["instant"].isin(list(instants))]
    num = [c for c in sub.columns if c not in IDS and c not in ("status", "instant", "last")
           and pd.api.types.is_numeric_dtype(sub[c])]
    table = sub.groupby(IDS, sort=False)[num].mean().reset_index()
    status = sub.sort_values("instant").groupby(IDS, sort=False)["status"].last().reset_index()
    table = table.merge(status, on=IDS)
    ends = series.loc[series["instant"] == series["last"]].drop_duplicates(IDS)
    gone = ends[(ends["status"] != "complete") & (ends["instant"] < min(instants, default=0))]
    if len(gone):
        table = pd.concat([table, gone[IDS + ["status"]]], ignore_index=True)
    return Sample(table, artefacts, floor_margin)


def instants_after(series: pd.DataFrame, spin_up_s: float) -> list[int]:
    """The instants whose time (largest over the runs) is at or after the spin-up time
    (docs/postprocessing.md, "Instants and measures")."""
    last_times = series.groupby("instant")["time_s"].max()
    return [int(k) for k, t in last_times.items() if t >= spin_up_s - 1e-12]
