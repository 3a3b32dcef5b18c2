"""The reference's mesh: tanh-graded grid lines, the tensor grid cut into four triangles per
rectangle, and the direct location of points in it (docs/reference.md, Discretisation)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # scikit-fem loads on first use: evaluating a stored reference needs none
    from skfem import MeshTri

# Points this far outside the unit square are treated as round-off and clipped onto it.
_OUTSIDE_TOL = 1e-10


def graded_nodes(n_cells: int, grading: float) -> np.ndarray:
    """Return ``n_cells + 1`` grid lines in [0, 1], graded toward both ends (non-dimensional).

    ``grading`` is the tanh stretching parameter g >= 0: g = 0 gives a uniform grid, the ratio
    of the central to the end cell width is about cosh(g)^2.  The result is exactly
    symmetric, ``x == 1 - x[::-1]``.
    """
    n_cells = _check_n_cells(n_cells)
    try:
        grading = float(grading)
    except (TypeError, ValueError):
        grading = float("nan")
    if not np.isfinite(grading) or grading < 0:
        raise ValueError(f"grading must be a finite number >= 0, got {grading!r}.")
    xi = np.linspace(-1.0, 1.0, n_cells + 1)
    x = 0.5 * (1.0 + xi) if grading == 0 else 0.5 * (1.0 + np.tanh(grading * xi) / np.tanh(grading))
    # Symmetrise exactly so that the mesh is a mirror image of itself to the last bit.
    x = 0.5 * (x + 1.0 - x[::-1])
    x[0], x[-1] = 0.0, 1.0
    return x


def _check_n_cells(n_cells: Any) -> int:
    if isinstance(n_cells, bool) or not isinstance(n_cells, int | np.integer):
        raise ValueError(f"n_cells must be a positive integer, got {n_cells!r}.")
    if n_cells <= 0:
        raise ValueError(f"n_cells must be a positive integer, got {n_cells!r}.")
    return int(n_cells)


def _cavity_mesh(xs: np.ndarray) -> MeshTri:
    """Tensor grid on lines ``xs`` (both directions), each rectangle cut into four triangles.

    Triangle number ``sub * n**2 + i * n + j`` is the bottom (sub 0), right (1), top (2) or
    left (3) triangle of rectangle (i, j), i counting in x and j in y; ``_locate`` relies on it.
    """
    from skfem import MeshTri

    n = len(xs) - 1
    gx, gy = np.meshgrid(xs, xs, indexing="ij")
    cx, cy = np.meshgrid(0.5 * (xs[:-1] + xs[1:]), 0.5 * (xs[:-1] + xs[1:]), indexing="ij")
    p = np.vstack((np.concatenate((gx.ravel(), cx.ravel())),
                   np.concatenate((gy.ravel(), cy.ravel()))))
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    i, j = i.ravel(), j.ravel()

    def v(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return a * (n + 1) + b

    c = (n + 1) ** 2 + i * n + j
    sw, se, ne, nw = v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)
    t = np.hstack((
        np.vstack((sw, se, c)),
        np.vstack((se, ne, c)),
        np.vstack((ne, nw, c)),
        np.vstack((nw, sw, c)),
    ))
    return MeshTri(p, t)


def _locate(xs: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Triangle index containing each point of ``points`` (M, 2), already inside [0, 1]^2."""
    n = len(xs) - 1
    x, y = points[:, 0], points[:, 1]
    i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, n - 1)
    j = np.clip(np.searchsorted(xs, y, side="right") - 1, 0, n - 1)
    s = (x - xs[i]) / (xs[i + 1] - xs[i])
    r = (y - xs[j]) / (xs[j + 1] - xs[j])
    # In the rectangle's own coordinates (s, r) the diagonals are r = s and r = 1 - s.
    sub = np.where(s >= 0.5, 1, 3)
    sub = np.where((r <= s) & (r <= 1.0 - s), 0, sub)
    sub = np.where((r >= s) & (r >= 1.0 - s), 2, sub)
    return sub * n * n + i * n + j


def _as_points(points: Any) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must have shape (M, 2) in x/L, y/L; got shape {pts.shape}.")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points must be finite.")
    if np.any(pts < -_OUTSIDE_TOL) or np.any(pts > 1.0 + _OUTSIDE_TOL):
        bad = pts[np.any((pts < -_OUTSIDE_TOL) | (pts > 1.0 + _OUTSIDE_TOL), axis=1)][0]
        raise ValueError(
            f"points must lie in the unit square [0, 1]^2 (x/L, y/L); got e.g. {bad.tolist()}."
        )
    return np.clip(pts, 0.0, 1.0)
