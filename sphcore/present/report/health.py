"""Run health for the report's answer: which runs are doubtful (a particle flaring beyond
HOT_SPEED U, dt above the viscous limit, not steady at the end, diverged), which claims rest
on them, and the sentence per scheme that says so."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from sphcore.present.report.claims import DECIDING
from sphcore.present.report.formatting import _as_bool, fmt
from sphcore.present.report.tables import LAYOUT_NAMES

HOT_SPEED = 2.0


def _finite(values: Sequence[float]) -> list[float]:
    return [v for v in values if isinstance(v, float | int) and math.isfinite(v)]


def _num2(x: float) -> str:
    """Two significant digits, no exponent for ordinary sizes."""
    if not math.isfinite(x):
        return "–"
    if x == 0:
        return "0"
    if abs(x) >= 10:
        return f"{x:.0f}"
    text = f"{x:.2g}"
    return text if "e" not in text else fmt(x, 2)


def claim_cases(cid: int, resolutions: Sequence[int], cfg: Any) -> set[tuple[str, int, bool]]:
    """The case groups (distribution, n, relaxed) a claim compares (sphcore.post.verdicts)."""
    dists = ("regular", "pseudorandom", "random")
    high = [n for n in resolutions if n >= cfg.claim_min_n]
    if cid in (1, 2, 6):
        return {(d, n, False) for d in dists for n in high}
    if cid == 3:
        return {(d, n, False) for d in dists for n in (20, 40)}
    if cid == 4:
        return {(d, n, False) for d in dists for n in (60, 80)}
    if cid == 5:
        return {("random", 60, False), ("random", 60, True)}
    return set()


@dataclasses.dataclass
class Doubt:
    """What makes a scheme's runs doubtful: artefacts (a particle flaring beyond HOT_SPEED U,
    dt above the viscous limit) and runs that are not steady at the end."""

    unsteady: list[str]
    runs: int
    hot: list[tuple[str, float]]
    over_limit: dict[int, float]  # n -> dt / viscous limit where > 1
    groups: set[tuple[str, int, bool]]  # the artefact case groups (claims' cases only)


def doubts(groups: pd.DataFrame, scheme: str, timestep: Mapping[str, Any]) -> Doubt:
    """The scheme's doubtful runs: not steady (the tables' ``steady`` column), and the
    artefacts: max speed above HOT_SPEED U, or dt above the viscous limit at that n."""
    sub = groups[groups["scheme"] == scheme]
    over = {int(n): float(x) for n, x in timestep.get("viscous_ratio", {}).get(scheme, {}).items()
            if x > 1.0 + 1e-9}
    unsteady, hot, bad = [], [], set()
    for _, r in sub.iterrows():
        key = (str(r["distribution"]), int(r["n"]), _as_bool(r["relaxed"]))
        start = str(r.get("start", "layout"))
        name = f"{r['distribution']}_{int(r['n'])}" + ("" if start == "layout" else f"_{start}")
        if "steady" in r and r["steady"] is not None and not pd.isna(r["steady"]) \
                and not bool(r["steady"]):
            unsteady.append(name)
        speed = r.get("max_speed_over_U", math.nan)
        flaring = isinstance(speed, float) and math.isfinite(speed) and speed > HOT_SPEED
        if flaring:
            hot.append((name, speed))
        if (flaring or key[1] in over) and start != "packed":  # packed twins: in no claim
            bad.add(key)
    return Doubt(unsteady, len(sub), hot, over, bad)


def resting_claims(claim_ids: Sequence[int], resolutions: Sequence[int], cfg: Any,
                   doubt: Doubt, changed: set[int], parts: pd.DataFrame | None,
                   scheme: str) -> list[int]:
    """The claims that rest on the artefact runs: those whose verdict changes without them,
    claim 4 (it is about them), and those whose deciding comparison names such a case."""
    out = []
    for cid in claim_ids:
        if not claim_cases(cid, resolutions, cfg) & doubt.groups:
            continue
        named = False
        if parts is not None and not parts.empty:
            sel = parts[(parts["scheme"].astype(str) == scheme)
                        & (parts["claim_id"].astype(int) == cid)
                        & parts["measure"].isin(DECIDING.get(cid, ()))]
            ids = {m.group(0) for label in sel["part"].astype(str)
                   for m in re.finditer(r"\b(?:regular|pseudorandom|random)_\d+\b", label)}
            named = bool(ids & {f"{d}_{n}" for d, n, _ in doubt.groups})
        if cid in changed or cid == 4 or named:
            out.append(cid)
    return out


def health_sentence(doubt: Doubt, affected: Sequence[int], groups: pd.DataFrame,
                    scheme: str, tolerance: float) -> str:
    """One sentence on the artefacts and the steadiness of a scheme's runs, with the claims
    resting on the artefacts."""
    items = []
    sub = groups[groups["scheme"] == scheme]
    if {"runs", "complete"} <= set(sub.columns):
        broke = sub[sub["complete"] < sub["runs"]]
        if len(broke):
            items.append("runs diverged (a particle left the domain): " + ", ".join(
                f"{int(r['runs'] - r['complete'])} of {int(r['runs'])} "
                f"{LAYOUT_NAMES.get(str(r['distribution']), r['distribution'])} "
                f"{int(r['n'])}²" + (" relaxed" if bool(r.get("relaxed", False)) else "")
                for _, r in broke.iterrows()))
    for n, x in sorted(doubt.over_limit.items()):
        items.append(f"at {n}² dt is {x:.2f}× the viscous limit")
    if doubt.hot:
        top = max(doubt.hot, key=lambda t: t[1])
        items.append(f"{len(doubt.hot)} run{'s' if len(doubt.hot) > 1 else ''} end"
                     f"{'' if len(doubt.hot) > 1 else 's'} with particles faster than "
                     f"{HOT_SPEED:g} U (up to {_num2(top[1])} U, {top[0]})")
    if items:
        s = " and ".join(items)
        if affected:
            ids = " and ".join(str(c) for c in affected) if len(affected) <= 2 else \
                ", ".join(str(c) for c in affected)
            s += (f", so claim{'s' if len(affected) > 1 else ''} {ids} rest"
                  f"{'' if len(affected) > 1 else 's'} on artefacts")
    else:
        speed = _finite(list(sub.get("max_speed_over_U", pd.Series(dtype=float))))
        top = f"no particle is faster than {fmt(max(speed), 3)} U and " if speed else ""
        s = f"no artefacts: {top}dt stays within its limits"
    steady = doubt.runs - len(doubt.unsteady)
    if doubt.unsteady and len(doubt.unsteady) <= 2:
        s += ("; " + " and ".join(doubt.unsteady) + (" is" if len(doubt.unsteady) == 1 else
                                                     " are") + " not steady at the end")
    elif doubt.unsteady:
        count = f"none of the {doubt.runs} runs is" if steady == 0 else \
            f"only {steady} of the {doubt.runs} runs {'is' if steady == 1 else 'are'}"
        s += (f"; {count} steady at the end (kinetic energy or error still changing by "
              f"{tolerance:.0%} or more over the last third), hence the verdicts over time")
    return s[0].upper() + s[1:] + " (section 4)."
