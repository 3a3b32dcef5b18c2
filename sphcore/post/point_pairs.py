"""Pairs of points closer than a radius, by a cell list in NumPy: the post step's only
spatial search (scipy.spatial, which it replaced, took a third of a ``fields`` job to import).
"""

from __future__ import annotations

import math

import numpy as np


def pairs_within(points: np.ndarray, x: np.ndarray, radius: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every pair (point p, particle j) with |points[p] - x[j]| <= radius (same length unit).

    Returns (p, j, distance) as arrays, ordered by p, then by j: a sum over the pairs of one
    point runs in ascending particle index whatever the cell layout.
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    x = np.atleast_2d(np.asarray(x, dtype=float))
    empty = (np.empty(0, np.intp), np.empty(0, np.intp), np.empty(0))
    if points.shape[0] == 0 or x.shape[0] == 0:
        return empty
    if not radius > 0:
        raise ValueError(f"pairs_within: radius must be positive, got {radius!r}")
    lo = np.minimum(points.min(axis=0), x.min(axis=0))
    ncx, ncy = (np.floor((np.maximum(points.max(axis=0), x.max(axis=0)) - lo) / radius)
                .astype(np.int64) + 1)
    cx = np.floor((x[:, 0] - lo[0]) / radius).astype(np.int64)
    cy = np.floor((x[:, 1] - lo[1]) / radius).astype(np.int64)
    order = np.argsort(cy * ncx + cx, kind="stable")
    start = np.concatenate([[0], np.cumsum(np.bincount(cy * ncx + cx, minlength=ncx * ncy))])
    px = np.floor((points[:, 0] - lo[0]) / radius).astype(np.int64)
    py = np.floor((points[:, 1] - lo[1]) / radius).astype(np.int64)
    ids = np.arange(points.shape[0])
    ps, js = [], []
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            qx, qy = px + ox, py + oy
            ok = (qx >= 0) & (qx < ncx) & (qy >= 0) & (qy < ncy)
            cell = qy[ok] * ncx + qx[ok]
            first, count = start[cell], start[cell + 1] - start[cell]
            # expand each point's cell range [first, first + count) into candidate pairs
            offset = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
            ps.append(np.repeat(ids[ok], count))
            js.append(order[np.repeat(first, count) + offset])
    p = np.concatenate(ps)
    j = np.concatenate(js)
    d = np.hypot(points[p, 0] - x[j, 0], points[p, 1] - x[j, 1])
    keep = d <= radius
    p, j, d = p[keep], j[keep], d[keep]
    sort = np.lexsort((j, p))
    return p[sort], j[sort], d[sort]


def min_pair_distance(x: np.ndarray) -> float:
    """Smallest distance between two of the points x (N, 2) (same unit as x); NaN for fewer
    than two finite points."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x).all(axis=1)]
    if x.shape[0] < 2:
        return math.nan
    extent = float(np.ptp(x, axis=0).max())
    if extent == 0.0:
        return 0.0
    # start at the mean spacing; widen until some pair other than a point itself is found
    radius = extent / math.sqrt(x.shape[0])
    while True:
        p, j, d = pairs_within(x, x, radius)
        other = p != j
        if other.any():
            return float(d[other].min())
        radius *= 2.0
