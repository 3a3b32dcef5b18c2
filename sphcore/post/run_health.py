"""Run health: which runs are doubtful (a particle flaring beyond ``hot_speed`` U, dt above the
viscous limit, not steady at the end) and which claims rest on them. Every threshold is a
postprocessing key (docs/postprocessing.md, "Run health"); the report only words the result."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping, Sequence

import pandas as pd

from sphcore.params import DISTRIBUTIONS
from sphcore.post.config import PostConfig
from sphcore.post.tables import table_bool
from sphcore.post.verdicts import NOISE, PRIMARY_ERROR

# the measures whose comparisons decide each claim (sphcore.post.verdicts)
DECIDING = {1: (NOISE,), 2: (NOISE,), 3: (PRIMARY_ERROR,), 4: (PRIMARY_ERROR,),
            5: (PRIMARY_ERROR, NOISE), 6: (PRIMARY_ERROR, NOISE)}


def claim_cases(cid: int, resolutions: Sequence[int], cfg: PostConfig
                ) -> set[tuple[str, int, bool]]:
    """The case groups (distribution, n, relaxed) a claim compares (sphcore.post.verdicts)."""
    high = [n for n in resolutions if n >= cfg.claim_min_n]
    if cid in (1, 2, 6):
        return {(d, n, False) for d in DISTRIBUTIONS for n in high}
    if cid == 3:
        return {(d, n, False) for d in DISTRIBUTIONS for n in (20, 40)}
    if cid == 4:
        return {(d, n, False) for d in DISTRIBUTIONS for n in (60, 80)}
    if cid == 5:
        return {("random", 60, False), ("random", 60, True)}
    return set()


@dataclasses.dataclass
class Doubt:
    """What makes a scheme's runs doubtful: artefacts (a particle flaring beyond hot_speed U,
    dt above the viscous limit) and runs that are not steady at the end."""

    unsteady: list[str]
    runs: int
    hot: list[tuple[str, float]]
    over_limit: dict[int, float]  # n -> dt / viscous limit where > 1
    groups: set[tuple[str, int, bool]]  # the artefact case groups (claims' cases only)


def doubts(groups: pd.DataFrame, scheme: str, viscous_ratio: Mapping[int, float],
           cfg: PostConfig) -> Doubt:
    """The scheme's doubtful runs: not steady (the tables' ``steady`` column), and the
    artefacts: max speed above cfg.hot_speed U, or dt above the viscous limit at that n
    (``viscous_ratio``: n -> dt / viscous limit)."""
    sub = groups[groups["scheme"] == scheme]
    over = {int(n): float(x) for n, x in viscous_ratio.items() if x > 1.0 + 1e-9}
    unsteady, hot, bad = [], [], set()
    for _, r in sub.iterrows():
        key = (str(r["distribution"]), int(r["n"]), table_bool(r["relaxed"]))
        start = str(r.get("start", "layout"))
        name = f"{r['distribution']}_{int(r['n'])}" + ("" if start == "layout" else f"_{start}")
        if "steady" in r and r["steady"] is not None and not pd.isna(r["steady"]) \
                and not bool(r["steady"]):
            unsteady.append(name)
        speed = r.get("max_speed_over_U", math.nan)
        flaring = isinstance(speed, float) and math.isfinite(speed) and speed > cfg.hot_speed
        if flaring:
            hot.append((name, speed))
        if (flaring or key[1] in over) and start != "packed":  # packed twins: in no claim
            bad.add(key)
    return Doubt(unsteady, len(sub), hot, over, bad)


def resting_claims(claim_ids: Sequence[int], resolutions: Sequence[int], cfg: PostConfig,
                   doubt: Doubt, changed: set[int], parts: pd.DataFrame | None,
                   scheme: str) -> list[int]:
    """The claims that rest on the artefact runs: those whose verdict changes without them,
    claim 4 (it is about them), and those whose deciding comparison names such a case."""
    out = []
    names = "|".join(DISTRIBUTIONS)
    for cid in claim_ids:
        if not claim_cases(cid, resolutions, cfg) & doubt.groups:
            continue
        named = False
        if parts is not None and not parts.empty:
            sel = parts[(parts["scheme"].astype(str) == scheme)
                        & (parts["claim_id"].astype(int) == cid)
                        & parts["measure"].isin(DECIDING.get(cid, ()))]
            ids = {m.group(0) for label in sel["part"].astype(str)
                   for m in re.finditer(rf"\b(?:{names})_\d+\b", label)}
            named = bool(ids & {f"{d}_{n}" for d, n, _ in doubt.groups})
        if cid in changed or cid == 4 or named:
            out.append(cid)
    return out
