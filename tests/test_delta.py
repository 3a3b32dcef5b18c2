"""The `delta` scheme against docs/schemes/delta.md: the Wendland C2 kernel, an independent
NumPy transcription (tests/delta_transcription.py, written from the formulation alone) for one
evaluation and three steps, the rest state of any layout, momentum conservation between fluid
particles, thread independence, the formulation's constants, and a spun-up cavity vortex."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from delta_transcription import evaluate as np_evaluate
from delta_transcription import run as np_run
from delta_transcription import sound_speed_auto, timestep
from delta_transcription import wendland_dwdr as np_dwdr
from delta_transcription import wendland_w as np_w

from sphcore.cavity.case import cavity_particles
from sphcore.cavity.layouts import fluid_layout, regular_layout
from sphcore.params import CaseSpec
from sphcore.schemes.delta import scheme as delta
from sphcore.schemes.delta.equations import DeltaConstants, evaluate
from sphcore.schemes.delta.params import DeltaParams
from sphcore.schemes.delta.stepping import advance
from sphcore.solver import kernel_arrays
from sphcore.solver.kernels import (
    WENDLAND_SUPPORT,
    wendland_dwdr,
    wendland_pair,
    wendland_sigma,
    wendland_w,
)
from sphcore.solver.loop import simulate
from sphcore.solver.neighbours import new_pair_rows, new_verlet_rows

# L = U = rho0 = 1 and nu = 0.01 (Re = 100) keep the steps few
UNIT = dict(length=1.0, lid_speed=1.0, rho0=1.0, eta=0.01)
CONFIG = Path(__file__).resolve().parents[1] / "config.yaml"


def test_wendland_c2_integrates_to_one_with_support_2h() -> None:
    # docs/schemes/delta.md, "Kernel": alpha = 7/(4 pi h^2), support 2h
    h = 0.37
    r = np.linspace(0.0, 2.0 * h, 200001)
    w = np.array([wendland_w(v, h) for v in r])
    integral = np.sum(0.5 * (w[1:] * r[1:] + w[:-1] * r[:-1]) * np.diff(r)) * 2.0 * math.pi
    assert integral == pytest.approx(1.0, abs=1e-9)
    assert wendland_w(0.0, h) == pytest.approx(wendland_sigma(h))  # (1 - 0)^4 (0 + 1)
    assert wendland_w(2.0 * h, h) == 0.0 and wendland_w(2.5 * h, h) == 0.0
    assert WENDLAND_SUPPORT == 2.0
    # a lattice sum at spacing h/6 (= Delta/4 at h = 1.5 Delta), off the lattice's sites
    d = h / 6.0
    k = np.arange(-20, 21)
    gx, gy = np.meshgrid(k * d + 0.3 * d, k * d + 0.2 * d)
    total = np.sum(kernel_arrays.wendland_w(np.hypot(gx, gy), h)) * d * d
    assert total == pytest.approx(1.0, abs=1e-4)


def test_wendland_c2_gradient_and_the_array_form() -> None:
    h = 0.5
    for r in np.linspace(0.01, 0.99, 37):
        fd = (wendland_w(r + 1e-6, h) - wendland_w(r - 1e-6, h)) / 2e-6
        assert wendland_dwdr(r, h) == pytest.approx(fd, rel=1e-6, abs=1e-9)
        w, f = wendland_pair(r, 2 * h, 1 / h, wendland_sigma(h))
        assert w == pytest.approx(wendland_w(r, h), rel=1e-13)
        assert f * r == pytest.approx(wendland_dwdr(r, h), rel=1e-12)  # grad W = W' x / r
        assert kernel_arrays.wendland_w(np.array([r]), h)[0] == pytest.approx(w, rel=1e-13)
        assert w == pytest.approx(np_w(np.array(r), h), rel=1e-13)  # the transcription's
        assert wendland_dwdr(r, h) == pytest.approx(np_dwdr(np.array(r), h), rel=1e-12)
    assert wendland_pair(0.0, 2 * h, 1 / h, wendland_sigma(h)) == (0.0, 0.0)  # no direction


def _constants(params: DeltaParams, nf: int, n: int) -> DeltaConstants:
    d = params.length / n
    return DeltaConstants(nf, params.h_factor * d, params.rho0 * d * d, params.rho0,
                          params.nu, params.c0(n), params.delta, params.viscous_eps,
                          params.length, delta.resolved_dt(params, n), 4 * d)


def numba_evaluate(fluid_x, fluid_u, fluid_rho, wall_x, wall_u, params: DeltaParams, n: int):
    """One compiled evaluation of the arrays given (fluid first, then walls)."""
    x = np.ascontiguousarray(np.vstack([fluid_x, wall_x]))
    u = np.vstack([fluid_u, wall_u])
    nf, nt = fluid_x.shape[0], x.shape[0]
    rho = np.concatenate([fluid_rho, np.full(nt - nf, params.rho0)])
    p = np.zeros(nt)
    ghost = np.zeros((nt, 2))
    a = np.zeros((nt, 2))
    drho = np.zeros(nt)
    # deliberately small rows: they must grow
    evaluate(_constants(params, nf, n), x, u, rho, p, new_verlet_rows(nt, 4),
             new_pair_rows(nt, 4), np.zeros(nt), ghost, a, drho, False)
    return dict(p=p[:nf], p_wall=p[nf:], rho_wall=rho[nf:], u_ghost=ghost[nf:], drho=drho[:nf],
                a=a[:nf])


def disturbed_state(n: int, params: DeltaParams, seed: int = 3):
    """A random layout of the unit cavity with random velocities and densities (+-2 %), the
    lid moving: every term of every rate is non-zero."""
    rng = np.random.default_rng(seed)
    state = cavity_particles(fluid_layout(CaseSpec("random", n, seed), params.length), n,
                             params)
    nf = state.n_fluid
    u = rng.normal(0.0, 0.1 * params.lid_speed, (nf, 2))
    rho = params.rho0 * (1.0 + 0.02 * rng.uniform(-1.0, 1.0, nf))
    return state.x[:nf].copy(), u, rho, state.x[nf:].copy(), state.v[nf:].copy()


def _kw(params: DeltaParams, n: int) -> dict:
    d = params.length / n
    return dict(spacing=d, h=params.h_factor * d, c0=params.c0(n), rho0=params.rho0,
                nu=params.nu, delta=params.delta)


def test_one_evaluation_matches_the_transcription() -> None:
    n = 12
    params = DeltaParams(**UNIT)
    xf, uf, rf, xw, uw = disturbed_state(n, params)
    got = numba_evaluate(xf, uf, rf, xw, uw, params, n)
    want = np_evaluate(xf, uf, rf, xw, uw, **_kw(params, n))
    for key in ("p", "p_wall", "rho_wall", "u_ghost", "drho", "a"):
        scale = np.max(np.abs(want[key]))
        assert scale > 0, key
        np.testing.assert_allclose(got[key], want[key], rtol=0, atol=1e-12 * scale,
                                   err_msg=key)


def test_three_symplectic_steps_match_the_transcription() -> None:
    n = 12
    params = DeltaParams(**UNIT)
    xf, uf, rf, xw, uw = disturbed_state(n, params, seed=5)
    nf = xf.shape[0]
    dt = delta.resolved_dt(params, n)
    want_x, want_u, want_rho = np_run(xf, uf, rf, xw, uw, dt, 3, **_kw(params, n))
    x = np.ascontiguousarray(np.vstack([xf, xw]))
    u = np.vstack([uf, uw])
    nt = x.shape[0]
    rho = np.concatenate([rf, np.full(nt - nf, params.rho0)])
    p = np.zeros(nt)
    mass = np.full(nt, params.rho0 * (params.length / n) ** 2)
    hist = np.zeros((3, 7))
    done, code, _, _, _ = advance(_constants(params, nf, n), x, u, rho, p, mass,
                                  np.zeros((nt, 2)), np.zeros(nt), True, 3, hist,
                                  new_verlet_rows(nt, 8), new_pair_rows(nt, 0), np.zeros(nt),
                                  np.zeros((nt, 2)), False)
    assert (done, code) == (3, 0)
    np.testing.assert_allclose(x[:nf], want_x, rtol=0, atol=1e-12 * params.length)
    np.testing.assert_allclose(u[:nf], want_u, rtol=0, atol=1e-12 * np.abs(want_u).max())
    np.testing.assert_allclose(rho[:nf], want_rho, rtol=0, atol=1e-12 * params.rho0)
    assert np.array_equal(x[nf:], xw) and np.array_equal(u[nf:], uw)  # walls never move


@pytest.mark.parametrize("distribution", ["regular", "random"])
def test_any_layout_with_the_lid_still_is_an_exact_rest_state(distribution: str) -> None:
    # docs/schemes/delta.md, "What to expect": rho = rho0 and u = 0 give p = 0, a = 0, D rho = 0
    params = DeltaParams(**UNIT, steps=20)
    n = 14
    state = cavity_particles(fluid_layout(CaseSpec(distribution, n), params.length), n,
                             params, lid_speed=0.0)
    result = simulate(state, delta, params, progress=False)
    assert result.steps_done == 20
    end = result.particles
    assert np.array_equal(end.x, state.x)
    assert not end.v.any() and np.all(end.rho == params.rho0) and not end.p.any()


def test_fluid_pair_terms_conserve_momentum() -> None:
    # pressure and viscosity are antisymmetric in i, j: with the walls out of reach, sum m a = 0
    n = 12
    params = DeltaParams(**UNIT)
    xf, uf, rf, xw, uw = disturbed_state(n, params, seed=7)
    far = xw + 100.0 * params.length
    got = numba_evaluate(xf, uf, rf, far, uw, params, n)
    total = got["a"].sum(axis=0)
    assert np.all(np.abs(total) <= 1e-12 * np.abs(got["a"]).sum(axis=0))


def test_results_do_not_depend_on_thread_count() -> None:
    params = DeltaParams(**UNIT, steps=40)
    out = []
    for threads in (1, 2):
        state = cavity_particles(fluid_layout(CaseSpec("random", 16), params.length), 16,
                                 params)
        end = simulate(state, delta, params, threads=threads, progress=False).particles
        out.append((end.x, end.v, end.rho, end.p))
    for a, b in zip(out[0], out[1], strict=True):
        assert np.array_equal(a, b)


def test_the_formulations_constants() -> None:
    # docs/schemes/delta.md: delta = 0.1, h = 1.5 Delta (support 2h = 3 Delta), 0.01 h^2,
    # c0 = 10 U max(1, sqrt(n/Re)), dt = min(0.25 h/(c0 + U), 0.125 h^2/nu)
    p = DeltaParams()
    assert (p.delta, p.h_factor, p.viscous_eps, p.kernel, p.t_end) == \
        (0.1, 1.5, 0.01, "wendland_c2", 0.15)
    for n in (20, 40, 60, 80):
        assert p.c0(n) == pytest.approx(sound_speed_auto(p.lid_speed, n, p.reynolds))
        h = 1.5 * p.length / n
        assert delta.resolved_dt(p, n) == pytest.approx(timestep(h, p.c0(n), p.lid_speed,
                                                                 p.nu), rel=1e-14)
    # the values docs/schemes/delta.md states at Re = 1 (two significant digits)
    for n, dt in {20: 4.1e-4, 40: 1.46e-4, 60: 7.8e-5, 80: 4.4e-5}.items():
        assert delta.resolved_dt(p, n) == pytest.approx(dt, rel=0.01)
    # config.yaml's numerics.delta is the formulation's
    block = yaml.safe_load(CONFIG.read_text())["numerics"]["delta"]
    assert block == {"sound_speed": "auto", "dt": "auto", "t_end": 0.15, "steps": None,
                     "h_factor": 1.5, "delta": 0.1, "viscous_eps": 0.01,
                     "kernel": "wendland_c2"}


def test_re100_run_spins_up_one_clockwise_vortex() -> None:
    n = 20
    params = DeltaParams(**UNIT, t_end=2.0)
    state = cavity_particles(regular_layout(n, params.length), n, params)
    result = simulate(state, delta, params, progress=False)
    assert result.status == "complete"
    end = result.particles
    nf = end.n_fluid
    x, v = end.x[:nf], end.v[:nf]
    top = x[:, 1] > 0.75
    bottom = x[:, 1] < 0.25
    assert v[top, 0].mean() > 0.1 and v[bottom, 0].mean() < 0  # clockwise, lid to the right
    assert np.all(np.abs(end.rho[:nf] / params.rho0 - 1) < 0.05)
    assert result.history["fluid_in_walls"][-1] == 0
