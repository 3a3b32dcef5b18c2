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
    if walls == "lattice":  # four lattice wall layers complete it everywhere (docs/schemes/tvf.md)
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


@pytest.mark.parametrize(("walls", "kernel"), SCHEMES)
def test_the_gradient_sum_is_the_direct_sum_over_the_support(walls: str, kernel: str) -> None:
    from sphcore.cavity.packing import KERNELS, SKIN, gradient_sum
    from sphcore.solver.neighbours import new_verlet_rows, refresh_verlet_rows

    n = 16
    d = L / n
    wx, _ = wall_particles(walls, n, L, 1e-3)
    fx = fluid_layout(CaseSpec("random", n, seed=3), L)
    x = np.ascontiguousarray(np.vstack([fx, wx]))
    kid, support = KERNELS[kernel]
    rows = refresh_verlet_rows(x, len(fx), support * d, SKIN * d, new_verlet_rows(len(x), 64))
    got = np.zeros((len(fx), 2))
    gradient_sum(x, len(fx), d, kid, d * d, rows.cand, rows.ncand, rows.start,
                 rows.grid.shape[1], got)
    sep = x[: len(fx), None, :] - x[None, :, :]  # x_ij = x_i - x_j, every pair
    r = np.hypot(sep[..., 0], sep[..., 1])
    q = r / d
    if kid == 0:  # dW/dr of the cubic spline, sigma = 15 / (7 pi h^2)
        sigma = 15.0 / (7.0 * np.pi * d * d)
        dw = np.where(q <= 1.0, sigma / d * (-2.0 * q + 1.5 * q * q),
                      -0.5 * sigma / d * np.maximum(2.0 - q, 0.0) ** 2)
    else:  # of the quintic spline, sigma = 7 / (478 pi h^2)
        sigma = 7.0 / (478.0 * np.pi * d * d)
        dw = -5.0 * sigma / d * sum(c * np.maximum(a - q, 0.0) ** 4
                                    for a, c in ((3.0, 1.0), (2.0, -6.0), (1.0, 15.0)))
    f = np.divide(dw, r, out=np.zeros_like(r), where=r > 0)  # grad_i W = W'(r) x_ij / r
    want = d * d * (f[..., None] * sep).sum(axis=1)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


def test_packing_runs_on_the_threads_it_is_given_with_the_same_positions(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import numba

    import sphcore.cavity.packing as packing

    n = 12
    d = L / n
    wx, _ = wall_particles("lattice", n, L, 1e-3)
    x0 = fluid_layout(CaseSpec("random", n, seed=5), L)
    seen = []
    descend = packing._descend

    def spy(*args):
        seen.append(numba.get_num_threads())
        return descend(*args)

    monkeypatch.setattr(packing, "_descend", spy)
    most = numba.config.NUMBA_NUM_THREADS
    numba.set_num_threads(most)
    one = pack(x0, wx, d, d, "quintic_spline", L, threads=1)
    assert set(seen) == {1}  # a job that claims one core runs on one thread
    seen.clear()
    every = pack(x0, wx, d, d, "quintic_spline", L, threads=most)
    assert set(seen) == {most}
    np.testing.assert_array_equal(one.x, every.x)
    with pytest.raises(ValueError, match="threads"):
        pack(x0, wx, d, d, "quintic_spline", L, threads=0)
