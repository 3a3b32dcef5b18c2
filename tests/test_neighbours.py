"""Cell-linked-list neighbour search equals brute force (strict r < radius)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sphcore.neighbours import find_neighbours


def distances(x: np.ndarray) -> np.ndarray:
    return np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(-1))


def brute_pairs(x: np.ndarray, radius: float) -> set[tuple[int, int]]:
    i, j = np.nonzero(distances(x) < radius)
    return {(a, b) for a, b in zip(i.tolist(), j.tolist(), strict=True) if a != b}


def off_boundary(pairs: set[tuple[int, int]], x: np.ndarray, radius: float) -> set:
    """Pairs not within round-off of r = radius: on a lattice with radius = 2d, pairs exactly
    2d apart pass or fail the strict test depending on the last bit (and carry zero weight)."""
    d = distances(x)
    return {(i, j) for i, j in pairs if abs(d[i, j] - radius) > 1e-12 * radius}


def cell_pairs(x: np.ndarray, radius: float) -> set[tuple[int, int]]:
    lo, hi = float(x.min()), float(x.max())
    nbr, _, cnt = find_neighbours(x, radius, lo, hi, 4)
    out = set()
    for i in range(x.shape[0]):
        row = nbr[i, : cnt[i]]
        assert np.all(np.diff(row) > 0), "rows are sorted by index with no duplicates"
        out |= {(i, int(j)) for j in row}
    return out


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 300), seed=st.integers(0, 2**31 - 1),
       radius=st.floats(0.01, 0.4))
def test_random_sets_match_brute_force(n: int, seed: int, radius: float) -> None:
    x = np.random.default_rng(seed).uniform(0, 1, size=(n, 2))
    assert cell_pairs(x, radius) == brute_pairs(x, radius)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 20), seed=st.integers(0, 2**31 - 1), jitter=st.floats(0, 0.49))
def test_jittered_lattices_match_brute_force(n: int, seed: int, jitter: float) -> None:
    d = 1.0 / n
    c = (np.arange(n) + 0.5) * d
    xx, yy = np.meshgrid(c, c)
    x = np.column_stack([xx.ravel(), yy.ravel()])
    x += np.random.default_rng(seed).uniform(-jitter * d, jitter * d, size=x.shape)
    radius = 2 * d  # the solver's support: lattice pairs sit exactly on the boundary
    got, want = cell_pairs(x, radius), brute_pairs(x, radius)
    assert off_boundary(got, x, radius) == off_boundary(want, x, radius)
    assert got <= brute_pairs(x, radius * (1 + 1e-12))  # nothing beyond round-off of 2d


def test_coincident_particles_are_neighbours() -> None:
    x = np.array([[0.5, 0.5], [0.5, 0.5], [0.9, 0.9]])
    assert cell_pairs(x, 0.1) == {(0, 1), (1, 0)}
