"""The step's per-particle loops run in parallel (solver.particle_loops) and still give what a
serial loop gives: the two largest displacements, the first failing particle, an undone step,
and a kinetic energy summed in particle order; at one thread and at two."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from sphcore.params import CaseSpec
from sphcore.records import FAIL_LEFT, FAIL_NONE, H_KE, HISTORY_FIELDS
from sphcore.schemes import get_scheme
from sphcore.schemes.paper.params import PaperParams
from sphcore.schemes.tvf.params import TVFParams
from sphcore.solver.neighbours import largest_two_displacements
from sphcore.solver.particle_loops import first_failure, minimum_of

THREADS = [1, min(2, numba.config.NUMBA_NUM_THREADS)]


@pytest.fixture(params=THREADS, ids=lambda t: f"{t}thr")
def threads(request):
    before = numba.get_num_threads()
    numba.set_num_threads(request.param)
    yield request.param
    numba.set_num_threads(before)


@pytest.mark.parametrize("n", [1, 63, 64, 65, 1000, 6401])
def test_the_two_largest_displacements_are_those_of_a_sort(threads, n) -> None:
    rng = np.random.default_rng(n)
    xref = rng.uniform(0.0, 1.0, (n + 7, 2))  # 7 walls after the fluid, never looked at
    x = xref + rng.normal(0.0, 1e-3, xref.shape)
    if n > 2:
        x[n // 3] = x[2 * n // 3] = xref[n // 3] + 0.05  # a tie at the top: both count
        xref[2 * n // 3] = xref[n // 3]
    x[n:] += 1.0  # a wall that moved would top the list: it must not be scanned
    d2 = np.sort(((x[:n] - xref[:n]) ** 2).sum(1))[::-1]
    first, second = largest_two_displacements(x, xref, n)
    assert first == d2[0]
    assert second == (d2[1] if n > 1 else 0.0)


def test_rows_never_built_always_ask_for_a_build(threads) -> None:
    x = np.zeros((300, 2))
    first, second = largest_two_displacements(x, np.full((300, 2), np.nan), 300)
    assert not (np.sqrt(first) + np.sqrt(second) < 1.0)  # the refresh test: nan -> rebuild


def test_the_first_failure_is_the_lowest_failing_particle() -> None:
    codes = np.zeros(500, np.int8)
    assert first_failure(codes) == (FAIL_NONE, -1)
    codes[[417, 96, 300]] = [1, FAIL_LEFT, 1]
    assert first_failure(codes) == (FAIL_LEFT, 96)


def test_the_minimum_of_the_first_n_values(threads) -> None:
    values = np.random.default_rng(1).uniform(1.0, 2.0, 1001)
    values[1000] = 0.0  # past n: not looked at
    assert minimum_of(values, 1000) == values[:1000].min()
    assert minimum_of(values, 0) == np.inf


def _stepper(scheme_name: str):
    scheme = get_scheme(scheme_name)
    params = PaperParams(steps=10) if scheme_name == "paper" else TVFParams(steps=10)
    from sphcore.cavity.case import initial_particles

    state = initial_particles(CaseSpec("random", 30), params)
    return scheme.Stepper(state, params)


@pytest.mark.parametrize("scheme_name", ["paper", "tvf"])
def test_a_step_that_throws_two_particles_out_stops_at_the_lower_and_is_undone(
        threads, scheme_name) -> None:
    stepper = _stepper(scheme_name)
    hist = np.full((5, len(HISTORY_FIELDS)), np.nan)
    assert stepper.advance(True, 2, hist)[:2] == (2, FAIL_NONE)
    s = stepper.state
    n = s.n_fluid
    s.v[[n - 3, 7]] = [[0.0, 1e6], [-1e6, 0.0]]  # both leave the cavity in one step
    before = {name: getattr(s, name).copy() for name in ("x", "v", "rho", "p", "e")
              if getattr(s, name, None) is not None}
    done, code, bad = stepper.advance(False, 3, hist)
    assert (done, code, bad) == (0, FAIL_LEFT, 7)
    for name in ("x", "v"):
        np.testing.assert_array_equal(getattr(s, name), before[name], err_msg=name)
    if scheme_name == "paper":  # the book's leapfrog also undoes its density and energy
        for name in ("rho", "p", "e"):
            np.testing.assert_array_equal(getattr(s, name), before[name], err_msg=name)


@pytest.mark.parametrize("scheme_name", ["paper", "tvf"])
def test_the_kinetic_energy_is_summed_in_particle_order(threads, scheme_name) -> None:
    stepper = _stepper(scheme_name)
    hist = np.full((30, len(HISTORY_FIELDS)), np.nan)
    assert stepper.advance(True, 30, hist)[:2] == (30, FAIL_NONE)
    s = stepper.state
    total = 0.0
    for i in range(s.n_fluid):  # the serial sum, term by term as the formulation writes it
        total += 0.5 * s.mass[i] * (s.v[i, 0] ** 2 + s.v[i, 1] ** 2)
    assert total > 0.0
    assert hist[29, H_KE] == total
