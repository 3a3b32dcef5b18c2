"""Packed starts: the residual descent on the kernel-gradient sum and the layout measures."""

from __future__ import annotations

import numpy as np
import pytest

from sphcore.cavity.layouts import fluid_layout, regular_layout
from sphcore.cavity.packing import layout_quality, pack
from sphcore.cavity.walls import wall_particles
from sphcore.params import CaseSpec

L = 1e-3
SCHEMES = [("lines", "cubic_spline"), ("lattice", "quintic_spline")]


@pytest.mark.parametrize(("walls", "kernel"), SCHEMES)
def test_regular_lattice_has_zero_residual_in_the_interior(walls: str, kernel: str) -> None:
    n = 20
    d = L / n
    wx, _ = wall_particles(walls, n, L, 1e-3)
    q = layout_quality(regular_layout(n, L), wx, d, d, kernel, L)
    assert q["residual_max_interior"] < 1e-12  # a lattice's gradient sums cancel exactly
    assert q["min_pair_distance_over_spacing"] == pytest.approx(1.0)
    if walls == "lattice":  # four lattice wall layers complete it everywhere (TVF.md)
        assert q["residual_max_near_wall"] < 1e-12
        assert q["number_density_error_max"] == pytest.approx(6.3e-5, rel=0.01)


@pytest.mark.parametrize(("walls", "kernel"), SCHEMES)
def test_packing_a_random_layout_lowers_the_residual_and_parts_close_pairs(
        walls: str, kernel: str) -> None:
    n = 20
    d = L / n
    wx, _ = wall_particles(walls, n, L, 1e-3)
    x0 = fluid_layout(CaseSpec("random", n, seed=4), L)
    before = layout_quality(x0, wx, d, d, kernel, L)
    res = pack(x0, wx, d, d, kernel, L)
    after = layout_quality(res.x, wx, d, d, kernel, L)
    assert res.converged and res.last_move_over_h < 1e-4
    # orders of magnitude lower, in the interior and near the walls
    assert after["residual_mean_interior"] < 1e-2 * before["residual_mean_interior"]
    assert after["residual_max_interior"] < 1e-2 * before["residual_max_interior"]
    assert after["residual_mean_near_wall"] < 2e-2 * before["residual_mean_near_wall"]
    # no pair closer than d/2 is left (the random start has some at 1e-2 d)
    assert before["min_pair_distance_over_spacing"] < 0.5 < \
        after["min_pair_distance_over_spacing"]
    # every particle stays d/2 off the walls
    assert res.x.min() >= 0.5 * d - 1e-15 and res.x.max() <= L - 0.5 * d + 1e-15


def test_a_packed_layout_is_reproducible_from_its_seed() -> None:
    n = 12
    d = L / n
    wx, _ = wall_particles("lattice", n, L, 1e-3)
    a = pack(fluid_layout(CaseSpec("random", n, seed=7), L), wx, d, d, "quintic_spline", L)
    b = pack(fluid_layout(CaseSpec("random", n, seed=7), L), wx, d, d, "quintic_spline", L)
    c = pack(fluid_layout(CaseSpec("random", n, seed=8), L), wx, d, d, "quintic_spline", L)
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.array_equal(a.x, c.x)


def test_the_descent_stops_at_its_cap_and_says_so() -> None:
    n = 12
    d = L / n
    wx, _ = wall_particles("lines", n, L, 1e-3)
    res = pack(fluid_layout(CaseSpec("random", n, seed=1), L), wx, d, d, "cubic_spline", L,
               max_iterations=5)
    assert res.iterations == 5 and not res.converged and res.last_move_over_h > 1e-4
