"""Shepard interpolation of a run's particles (fluid and walls) to points, the cell-centred
grid and the reference sampled on it (definitions: docs/postprocessing.md, Interpolation)."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from sphcore.files.runs import RunData
from sphcore.post.point_pairs import pairs_within
from sphcore.solver.kernel_arrays import CUBIC_SUPPORT as SUPPORT
from sphcore.solver.kernel_arrays import cubic_w

log = logging.getLogger("sphcore")

RefVelocity = Callable[[np.ndarray], np.ndarray]


def cell_centred_grid(grid_n: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centred coordinates c = (i + 1/2)/grid_n (grid_n,) and the (grid_n^2, 2) points
    (x/L, y/L), x fastest, so ``values.reshape(grid_n, grid_n)`` is indexed [iy, ix]."""
    c = (np.arange(grid_n) + 0.5) / grid_n
    xx, yy = np.meshgrid(c, c, indexing="xy")
    return c, np.column_stack([xx.ravel(), yy.ravel()])


def shepard_interpolate(x: np.ndarray, values: np.ndarray, volume: np.ndarray, h: float,
                        points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shepard-normalised SPH interpolation.

    x (M, 2) particle positions and points (P, 2) in the same length unit as h; values (M,) or
    (M, k); volume (M,) in that unit squared. Returns the interpolated values (P,) or (P, k)
    (NaN where no particle lies within 2h) and the kernel sum S (P,) = sum_j V_j W_j
    (dimensionless).
    """
    x = np.asarray(x, dtype=float)
    points = np.atleast_2d(np.asarray(points, dtype=float))
    vals = np.asarray(values, dtype=float)
    flat = vals.ndim == 1
    vals2 = vals[:, None] if flat else vals
    if x.shape[0] != vals2.shape[0] or x.shape[0] != np.shape(volume)[0]:
        raise ValueError("x, values and volume must have the same number of particles")
    rows, cols, dist = pairs_within(points, x, SUPPORT * h)
    w = cubic_w(dist, float(h))
    vw = np.asarray(volume, dtype=float)[cols] * w
    npts = points.shape[0]
    ksum = np.bincount(rows, weights=vw, minlength=npts)
    out = np.empty((npts, vals2.shape[1]))
    for k in range(vals2.shape[1]):
        out[:, k] = np.bincount(rows, weights=vw * vals2[cols, k], minlength=npts)
    with np.errstate(invalid="ignore", divide="ignore"):
        out /= ksum[:, None]
    out[ksum <= 0] = np.nan
    return (out[:, 0] if flat else out), ksum


@dataclass
class ParticleState:
    """Fluid and wall particles of one stored state, non-dimensional: positions x/L (M, 2),
    velocities u/U (M, 2), volumes V/L^2 (M,), smoothing length h/L; fluid first."""

    x: np.ndarray
    v: np.ndarray
    volume: np.ndarray
    h: float
    n_fluid: int
    time: float  # [s]
    step: int


def run_scales(run: RunData) -> dict[str, float]:
    """L [m], U [m/s], rho0 [kg/m^3], Delta = L/n [m], h [m] and particle mass [kg/m] of a run."""
    params = run.params
    length = float(params["length"])
    n = int(run.attrs["n"])
    spacing = float(run.attrs.get("spacing", length / n))
    return {
        "length": length,
        "lid_speed": float(params["lid_speed"]),
        "rho0": float(params["rho0"]),
        "spacing": spacing,
        "h": float(run.attrs.get("h", params.get("h_factor", 1.0) * spacing)),
        "mass": float(run.attrs.get("particle_mass", params["rho0"] * spacing**2)),
    }


def select_states(run: RunData, average_last: int = 1) -> list[dict[str, Any]]:
    """The last ``average_last`` stored states, oldest first, each a dict with x, v, rho [SI],
    time [s] and step. The final state is always the last one (a snapshot at the final step is
    the same state and is not counted twice)."""
    done = int(run.attrs.get("steps_done", run.attrs.get("steps", 0)))
    dt = float(run.attrs.get("dt", run.params.get("dt", math.nan)))
    final = {"x": run.final["x"], "v": run.final["v"], "rho": run.final["rho"],
             "time": done * dt, "step": done}
    earlier = [(step, snap) for step, snap in sorted(run.snapshots.items()) if step < done]
    keep = earlier[len(earlier) - (average_last - 1):] if average_last > 1 else []
    states = [{"x": s["x"], "v": s["v"], "rho": s["rho"],
               "time": float(s.get("time", step * dt)), "step": step} for step, s in keep]
    if len(states) + 1 < average_last:
        log.warning("%s: %d states requested for averaging, only %d stored",
                    run.attrs.get("case_id", "?"), average_last, len(states) + 1)
    return [*states, final]


def particle_state(run: RunData, state: Mapping[str, Any]) -> ParticleState:
    """Fluid particles of ``state`` plus the run's walls, scaled by L and U (see
    docs/postprocessing.md: fluid V = m/rho, wall V = m/rho0)."""
    sc = run_scales(run)
    length, speed = sc["length"], sc["lid_speed"]
    fluid_vol = sc["mass"] / np.asarray(state["rho"], dtype=float)
    wall_vol = np.full(run.walls_x.shape[0], sc["mass"] / sc["rho0"])
    return ParticleState(
        x=np.vstack([state["x"], run.walls_x]) / length,
        v=np.vstack([state["v"], run.walls_v]) / speed,
        volume=np.concatenate([fluid_vol, wall_vol]) / length**2,
        h=sc["h"] / length,
        n_fluid=int(np.shape(state["x"])[0]),
        time=float(state["time"]),
        step=int(state["step"]),
    )


def interpolate_velocity(state: ParticleState, points: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Velocity u/U, v/U (P, 2) at points (P, 2) in x/L, y/L, and the kernel sum S (P,)."""
    ok = np.isfinite(state.x).all(axis=1) & np.isfinite(state.v).all(axis=1) \
        & np.isfinite(state.volume)
    # A non-finite particle (only possible in a diverged run) would poison its neighbours.
    return shepard_interpolate(state.x[ok], state.v[ok], state.volume[ok], state.h, points)


def reference_grid(ref_velocity: RefVelocity, grid_n: int = 100
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reference on a cell-centred grid: (grid (G,), u/U (G, G), v/U (G, G)) [iy, ix]."""
    grid, points = cell_centred_grid(grid_n)
    vel = np.asarray(ref_velocity(points), dtype=float)
    return grid, vel[:, 0].reshape(grid_n, grid_n), vel[:, 1].reshape(grid_n, grid_n)
