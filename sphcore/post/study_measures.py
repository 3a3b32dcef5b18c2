"""Measures taken across a study's runs rather than within one: the grid points every run
covers (the common mask), the RMS over a mask, the lid corners left out of it, and whether a
run has become steady (docs/postprocessing.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from sphcore.post.verdicts import PRIMARY_ERROR


def common_mask(grids: Sequence[np.ndarray]) -> np.ndarray:
    """The grid points valid in every one of ``grids`` (boolean arrays of one shape;
    docs/postprocessing.md, "The three masks")."""
    mask = np.ones_like(grids[0], dtype=bool)
    for g in grids:
        mask &= np.asarray(g, dtype=bool)
    return mask


def lid_corner_mask(grid: np.ndarray, radius: float) -> np.ndarray:
    """True away from the two lid corners: grid points farther than ``radius`` (units of L)
    from (0, 1) and (1, 1); [iy, ix] on the cell-centred grid x/L = y/L = ``grid``
    (docs/postprocessing.md, "Every stored instant")."""
    x, y = np.meshgrid(grid, grid, indexing="xy")
    return (np.hypot(x, y - 1.0) > radius) & (np.hypot(x - 1.0, y - 1.0) > radius)


def masked_rms(field: np.ndarray, mask: np.ndarray) -> float:
    """RMS of ``field`` over the points of ``mask`` (NaN when none; docs/postprocessing.md,
    "Every stored instant")."""
    vals = np.asarray(field)[mask]
    vals = vals[np.isfinite(vals)]
    return float(np.sqrt(np.mean(vals**2))) if vals.size else math.nan


def steadiness(series: pd.DataFrame, history_change: dict[Any, float],
               tolerance: float) -> pd.DataFrame:
    """Per run: the change of the primary error over the last third of the run (last instant
    against the instant nearest 2/3 of the end time), the kinetic-energy change over the same
    span (``history_change``, keyed by (scheme, case_id)), and ``steady`` when both are within
    ``tolerance`` in magnitude (docs/postprocessing.md, "Steadiness")."""
    rows = []
    for (scheme, case), g in series.groupby(["scheme", "case_id"], sort=False):
        g = g.sort_values("time_s")
        t_end = float(g["time_s"].iloc[-1])
        ref = g.iloc[int(np.argmin(np.abs(g["time_s"].to_numpy() - 2.0 * t_end / 3.0)))]
        last = float(g[PRIMARY_ERROR].iloc[-1])
        change = (last - float(ref[PRIMARY_ERROR])) / last if last else math.nan
        ke = history_change.get((scheme, case), math.nan)
        steady = bool(abs(change) < tolerance and abs(ke) < tolerance)
        rows.append({"scheme": scheme, "case_id": case, "error_change_last_third": change,
                     "kinetic_energy_change_last_third": ke, "steady": steady})
    return pd.DataFrame(rows)
