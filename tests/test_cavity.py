"""Initial layouts and wall particles of the cavity."""

from __future__ import annotations

import numpy as np
import pytest

from sphcore.cavity.layouts import fluid_layout, particle_mass, regular_layout
from sphcore.cavity.walls import line_walls as wall_particles
from sphcore.params import CaseSpec

L = 1e-3
V = 1e-3


@pytest.mark.parametrize("n", [20, 40, 60, 80])
def test_wall_layout(n: int) -> None:
    x, v = wall_particles(n, L, V)
    d = L / n
    assert x.shape == (8 * n, 2)
    # no duplicates, all on the boundary of the square
    assert len({(round(a / d * 2), round(b / d * 2)) for a, b in x}) == 8 * n
    on_edge = np.isclose(x[:, 0], 0) | np.isclose(x[:, 0], L) | np.isclose(x[:, 1], 0) | \
        np.isclose(x[:, 1], L)
    assert on_edge.all()
    # spacing d/2 along each wall line
    for col, val in [(1, 0.0), (1, L), (0, 0.0), (0, L)]:
        line = np.sort(x[np.isclose(x[:, col], val), 1 - col])
        np.testing.assert_allclose(np.diff(line), d / 2, rtol=1e-9)
        np.testing.assert_allclose([line[0], line[-1]], [0.0, L], atol=1e-15)
    # the lid row, corners included, moves at (V, 0); every other wall particle is still
    lid = np.isclose(x[:, 1], L)
    assert lid.sum() == 2 * n + 1
    np.testing.assert_array_equal(v[lid], np.tile([V, 0.0], (2 * n + 1, 1)))
    np.testing.assert_array_equal(v[~lid], 0.0)


def test_regular_layout_is_cell_centred() -> None:
    n = 20
    x = regular_layout(n, L)
    d = L / n
    assert x.shape == (n * n, 2)
    np.testing.assert_allclose(np.unique(np.round(x[:, 0] / d - 0.5, 9)), np.arange(n))
    assert particle_mass(n, L, 1000.0) == pytest.approx(1000.0 * d * d)


@pytest.mark.parametrize("jitter", [0.0, 0.3, 0.9])
def test_pseudorandom_shift_within_jitter(jitter: float) -> None:
    n = 40
    d = L / n
    x = fluid_layout(CaseSpec("pseudorandom", n, seed=7, jitter=jitter), L)
    shift = x - regular_layout(n, L)
    assert np.abs(shift).max() <= jitter * d * (1 + 1e-12)
    if jitter > 0:
        # independent per coordinate and spread over the interval, not a constant offset
        assert np.abs(shift).max() > 0.9 * jitter * d
        assert abs(np.corrcoef(shift[:, 0], shift[:, 1])[0, 1]) < 0.1


def test_random_positions_within_bounds() -> None:
    n = 60
    d = L / n
    x = fluid_layout(CaseSpec("random", n, seed=3), L)
    assert x.shape == (n * n, 2)
    assert (x >= d / 2).all() and (x <= L - d / 2).all()
    # uniform: each quadrant holds about a quarter (binomial sd ~ 26 of 900)
    q = ((x[:, 0] > L / 2).astype(int) + 2 * (x[:, 1] > L / 2)).astype(int)
    assert np.all(np.abs(np.bincount(q, minlength=4) - 900) < 130)


@pytest.mark.parametrize("dist", ["pseudorandom", "random"])
def test_same_seed_same_layout_other_seed_other_layout(dist: str) -> None:
    a = fluid_layout(CaseSpec(dist, 20, seed=5), L)
    b = fluid_layout(CaseSpec(dist, 20, seed=5), L)
    c = fluid_layout(CaseSpec(dist, 20, seed=6), L)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_layout_independent_of_other_cases() -> None:
    # the stream depends on (seed, distribution, n) only, not on what ran before
    first = fluid_layout(CaseSpec("random", 40, seed=1), L)
    fluid_layout(CaseSpec("random", 20, seed=1), L)
    assert np.array_equal(first, fluid_layout(CaseSpec("random", 40, seed=1), L))
    assert not np.array_equal(first[:400], fluid_layout(CaseSpec("random", 20, seed=1), L))


@pytest.mark.parametrize("bad", [dict(distribution="hexagonal", n=20), dict(distribution="random",
                                 n=0), dict(distribution="pseudorandom", n=20, jitter=1.0)])
def test_bad_case_is_a_clear_error(bad: dict) -> None:
    with pytest.raises(ValueError, match="distribution|n \\(|jitter"):
        CaseSpec(**bad)


def test_pseudorandom_keeps_half_a_spacing_off_the_walls() -> None:
    n = 40
    d = L / n
    x = fluid_layout(CaseSpec("pseudorandom", n, seed=2), L)
    assert (x >= d / 2).all() and (x <= L - d / 2).all()
    # the literal reading (no mirror) puts boundary rows inside the wall force's range r0 = d/2
    raw = fluid_layout(CaseSpec("pseudorandom", n, seed=2, boundary="none"), L)
    assert (raw < d / 2).any()
    # the mirror only flips shifts that crossed the d/2 line: interior particles are unchanged
    interior = ((raw > d / 2) & (raw < L - d / 2)).all(axis=1)
    np.testing.assert_array_equal(x[interior], raw[interior])
