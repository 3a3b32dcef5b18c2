"""Run health in the report's words: the sentence per scheme that says which runs are doubtful
and which claims rest on them (the judgement itself: sphcore.post.run_health)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import pandas as pd

from sphcore.post.run_health import Doubt
from sphcore.present.report.formatting import fmt
from sphcore.present.report.tables import LAYOUT_NAMES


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


def health_sentence(doubt: Doubt, affected: Sequence[int], groups: pd.DataFrame,
                    scheme: str, hot_speed: float) -> str:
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
                     f"{hot_speed:g} U (up to {_num2(top[1])} U, {top[0]})")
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
        s += f"; {count} steady at the end"
    return s[0].upper() + s[1:] + " (section 4)."
