"""The numbers page 1 quotes, looked up and written: a case group's value in the report's
groups table, value and ratio ranges as text, and whether a lattice's noise is at its floor."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import pandas as pd

from sphcore.post.claim_sample import NOISE, NOISE_FLOOR
from sphcore.present.report.formatting import column_formatter
from sphcore.present.report.health import _finite, _num2


def group_value(groups: pd.DataFrame, scheme: str, dist: str, n: int, col: str,
       relaxed: bool = False) -> float:
    if col not in groups:
        return math.nan
    sel = groups[(groups["scheme"] == scheme) & (groups["distribution"] == dist)
                 & (groups["n"] == n) & (groups["start"] == ("relaxed" if relaxed else "layout"))
                 & (groups["complete"] > 0)]
    return float(sel[col].iloc[0]) if len(sel) else math.nan


def range_text(values: Sequence[float]) -> str:
    """'0.00055–0.0023' in one notation (column_formatter, two significant digits)."""
    v = _finite(values)
    if not v:
        return "–"
    f = column_formatter([min(v), max(v)], 2)
    lo, hi = f(min(v)), f(max(v))
    return lo if lo == hi else f"{lo}–{hi}"


def times_range(values: Sequence[float]) -> str:
    """'8.7–15×' (or '1.2×' when the range collapses)."""
    v = _finite(values)
    if not v:
        return "–"
    lo, hi = _num2(min(v)), _num2(max(v))
    if lo != hi and "." in lo + hi and max(v) < 10:
        lo, hi = (f"{x:.{max(len(lo.split('.')[-1]) if '.' in lo else 0, 1)}f}"
                  for x in (min(v), max(v)))
    return f"{lo}×" if lo == hi else f"{lo}–{hi}×"


def percent_range(ratios: Sequence[float]) -> str:
    """Ratios as signed per-cent changes: '−8 % to +3 %'."""
    v = _finite(ratios)
    if not v:
        return "–"

    def pc(r: float) -> str:
        d = round(100 * (r - 1))
        return f"{'+' if d > 0 else ('−' if d < 0 else '±')}{abs(d)}\u00a0%"
    lo, hi = pc(min(v)), pc(max(v))
    return lo if lo == hi else f"{lo} to {hi}"


def lattice_at_floor(groups: pd.DataFrame, scheme: str, n: int, cfg: Any) -> bool:
    """The regular lattice's noise at n is within noise_floor_margin of its measurement floor,
    so a ratio against it is a lower bound (the rule of post.claim_sample.Sample.at_floor)."""
    return bool(group_value(groups, scheme, "regular", n, NOISE)
                <= cfg.noise_floor_margin * group_value(groups, scheme, "regular", n, NOISE_FLOOR))
