"""The cavity's wall particles, one geometry per scheme (a scheme names its own in WALLS):
the paper's 8n particles on the wall lines, or the lattice continued outside the box."""

from __future__ import annotations

import numpy as np

from sphcore.cavity.layouts import spacing


def line_walls(n: int, length: float, lid_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """The paper's walls ON the four wall lines at spacing d/2: positions (8n, 2) [m] and
    velocities (8n, 2) [m/s], top (y = L, both top corners, moving at (V, 0)), bottom, left,
    right."""
    half = 0.5 * spacing(n, length)
    k_full = np.arange(0, 2 * n + 1) * half
    k_side = np.arange(1, 2 * n) * half
    top = np.column_stack([k_full, np.full_like(k_full, length)])
    bottom = np.column_stack([k_full, np.zeros_like(k_full)])
    left = np.column_stack([np.zeros_like(k_side), k_side])
    right = np.column_stack([np.full_like(k_side, length), k_side])
    x = np.vstack([top, bottom, left, right])
    v = np.zeros_like(x)
    v[: top.shape[0], 0] = lid_speed
    return x, v


def lattice_walls(n: int, length: float, lid_speed: float,
                  layers: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Dummy particles on the fluid lattice continued outside the box: ((i + 1/2) d,
    (j + 1/2) d) for i, j = -layers .. n + layers - 1 minus the n x n fluid cells, that is
    (n + 2 layers)^2 - n^2 particles (16n + 64 for four layers), corners filled. Every particle
    with y > L (the lid, its corner blocks included) moves at (V, 0), the others are still.
    Order: rows of increasing y, x fastest."""
    d = spacing(n, length)
    k = np.arange(-layers, n + layers)
    ii, jj = np.meshgrid(k, k, indexing="xy")
    outside = (ii < 0) | (ii >= n) | (jj < 0) | (jj >= n)
    x = np.column_stack([(ii[outside] + 0.5) * d, (jj[outside] + 0.5) * d])
    v = np.zeros_like(x)
    v[x[:, 1] > length, 0] = lid_speed
    return x, v


WALL_GEOMETRIES = {"lines": line_walls, "lattice": lattice_walls}


def wall_particles(geometry: str, n: int, length: float,
                   lid_speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Wall positions [m] and velocities [m/s] of the named geometry (a scheme's WALLS)."""
    if geometry not in WALL_GEOMETRIES:
        raise ValueError(f"unknown wall geometry {geometry!r}; known: {sorted(WALL_GEOMETRIES)}")
    return WALL_GEOMETRIES[geometry](n, length, lid_speed)
