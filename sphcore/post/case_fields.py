"""CaseFields: what the ``fields`` step computes for one case (SPH and reference velocity on
the grid, centreline profiles, particles, history) and the error fields derived from it.
Plain data, so that the metrics and tables that read it need not import the fields step."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sphcore.post.centrelines import Profile
from sphcore.post.config import PostConfig


@dataclass
class CaseFields:
    """Everything the ``fields`` step computes for one case (non-dimensional)."""

    meta: dict[str, Any]  # case id, distribution, n, seed, relaxed, status, scales, states
    config: PostConfig
    grid: np.ndarray  # (G,) cell-centred x/L = y/L
    sph: np.ndarray  # (G, G, 2) u/U, v/U [iy, ix]
    ref: np.ndarray  # (G, G, 2)
    kernel_sum: np.ndarray  # (G, G)
    profiles: dict[str, Profile]
    initial_x: np.ndarray  # (N, 2) x/L
    final_x: np.ndarray  # (N, 2) x/L
    final_v: np.ndarray  # (N, 2) u/U
    walls_x: np.ndarray  # (W, 2) x/L
    history: dict[str, np.ndarray]  # run history (SI, see sphcore.records.HISTORY_FIELDS)

    @property
    def valid(self) -> np.ndarray:
        """Grid points with kernel sum >= kernel_sum_min (docs/postprocessing.md, "Errors on
        the grid")."""
        return self.kernel_sum >= self.config.kernel_sum_min

    @property
    def speed_sph(self) -> np.ndarray:
        return np.hypot(self.sph[..., 0], self.sph[..., 1])

    @property
    def speed_ref(self) -> np.ndarray:
        return np.hypot(self.ref[..., 0], self.ref[..., 1])

    @property
    def rel_valid(self) -> np.ndarray:
        """Grid points where e_rel is defined: valid and |u_ref| >= rel_floor U
        (docs/postprocessing.md, "Errors on the grid")."""
        return self.valid & (self.speed_ref >= self.config.rel_floor)

    @property
    def e_abs(self) -> np.ndarray:
        """| |u_SPH| - |u_ref| | / U, NaN where masked (docs/postprocessing.md, "Errors on the
        grid")."""
        return np.where(self.valid, np.abs(self.speed_sph - self.speed_ref), np.nan)

    @property
    def e_rel(self) -> np.ndarray:
        """| |u_SPH| - |u_ref| | / |u_ref|, NaN where masked (docs/postprocessing.md, "Errors on
        the grid")."""
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.abs(self.speed_sph - self.speed_ref) / self.speed_ref
        return np.where(self.rel_valid, rel, np.nan)
