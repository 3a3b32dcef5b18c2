"""The Numba scheme against an independent brute-force transcription of FORMULATION, plus the
physical facts the equations must satisfy."""

from __future__ import annotations

import numpy as np
import pytest
from scheme_transcription import evaluate as np_evaluate
from scheme_transcription import leapfrog as np_leapfrog

from sphcore.cavity.case import cavity_particles
from sphcore.cavity.layouts import fluid_layout
from sphcore.params import CaseSpec, SchemeParams
from sphcore.schemes import paper
from sphcore.schemes.paper_equations import PaperConstants, evaluate, new_scratch
from sphcore.solver.loop import simulate as run_scheme
from sphcore.solver.neighbours import new_pair_rows, new_verlet_rows


def simulate(state, params, **kwargs):
    return run_scheme(state, paper, params, **kwargs)


def numba_evaluate(x, v, rho, mass, nf, h, spacing, p: SchemeParams):
    n = x.shape[0]
    rho = rho.copy()
    pr = np.zeros(n)
    a = np.zeros((n, 2))
    av = np.zeros((n, 2))
    de = np.zeros(n)
    eps = np.zeros((n, 3))
    k = PaperConstants(nf, h, p.rho0, p.sound_speed, p.eta, p.wall_r0_factor * spacing,
                       p.wall_strength, p.wall_p1, p.wall_p2, p.xsph_eps, p.length, p.dt)
    # deliberately small rows: they must grow
    evaluate(k, x, v, rho, pr, mass, new_verlet_rows(n, 4), new_pair_rows(n, 4), new_scratch(n),
             a, av, de, eps)
    return rho, pr, a, av, de


def disordered_cavity(n: int = 10, seed: int = 0, wall_gap: float = 0.3):
    """A jittered cavity with random velocities, non-uniform old densities and one fluid
    particle inside the wall-force range, so that every term is exercised."""
    p = SchemeParams()
    parts = cavity_particles(fluid_layout(CaseSpec("pseudorandom", n, seed=seed), p.length), n, p)
    rng = np.random.default_rng(seed)
    nf = parts.n_fluid
    parts.v[:nf] = rng.normal(0, 1e-3, size=(nf, 2))
    parts.rho[:nf] = p.rho0 * (1 + 0.05 * rng.standard_normal(nf))
    parts.x[0] = [0.5 * parts.spacing, wall_gap * parts.spacing]  # inside r0 = d/2 of the wall
    return p, parts


def test_evaluation_matches_transcription() -> None:
    p, s = disordered_cavity()
    ref = np_evaluate(s.x, s.v, s.rho, s.mass, s.n_fluid, s.h, s.spacing, p)
    got = numba_evaluate(s.x, s.v, s.rho, s.mass, s.n_fluid, s.h, s.spacing, p)
    nf = s.n_fluid
    for name, r, g in zip(("rho", "p", "a", "av", "de"), ref, got, strict=True):
        r, g = r[:nf], g[:nf]
        scale = np.abs(r).max()
        np.testing.assert_allclose(g, r, rtol=0, atol=1e-11 * scale, err_msg=name)
    # the wall force acts on particle 0 only, pushing it up, away from the bottom wall
    off = numba_evaluate(s.x, s.v, s.rho, s.mass, nf, s.h, s.spacing,
                         p.replace(wall_strength=0.0))
    push = got[2][:nf] - off[2][:nf]
    assert push[0, 1] > 0 and abs(push[0, 0]) < 1e-9 * push[0, 1]
    np.testing.assert_array_equal(push[1:], 0.0)


def test_leapfrog_matches_transcription() -> None:
    p, s = disordered_cavity(seed=1, wall_gap=0.48)
    s.rho[:] = p.rho0
    steps = 4
    xr, vr, rhor, er = np_leapfrog(s.x, s.v, s.mass, s.n_fluid, s.h, s.spacing, p, steps)
    res = simulate(s, p, steps=steps, progress=False)
    nf = s.n_fluid
    np.testing.assert_allclose(res.particles.x[:nf], xr[:nf], rtol=0, atol=1e-15)
    np.testing.assert_allclose(res.particles.v[:nf], vr[:nf], rtol=0, atol=1e-14)
    np.testing.assert_allclose(res.particles.e[:nf], er[:nf], rtol=1e-13)
    np.testing.assert_allclose(res.particles.rho[:nf], rhor[:nf], rtol=1e-13)


def test_normalised_density_keeps_rho0_in_any_layout() -> None:
    # FORMULATION's quirk: equal masses and rho_old = rho0 give rho0 exactly, in any layout
    for dist in ("regular", "pseudorandom", "random"):
        p = SchemeParams()
        s = cavity_particles(fluid_layout(CaseSpec(dist, 20, seed=4), p.length), 20, p)
        rho, pr, *_ = numba_evaluate(s.x, s.v, s.rho, s.mass, s.n_fluid, s.h, s.spacing, p)
        np.testing.assert_allclose(rho, p.rho0, rtol=1e-13)
        np.testing.assert_allclose(pr, p.sound_speed**2 * p.rho0, rtol=1e-13)


def test_regular_lattice_summation_density_is_rho0() -> None:
    # plain summation sum_j m_j W_ij over a regular lattice (h = spacing) reproduces rho0 to
    # the lattice quadrature error of the cubic spline (measured 8.6e-4)
    from sphcore.solver.kernels import cubic_w

    d = 1e-3 / 40
    rho0 = 1000.0
    k = np.arange(-3, 4)
    kx, ky = np.meshgrid(k, k)
    r = np.hypot(kx, ky).ravel() * d
    rho = sum(rho0 * d * d * cubic_w(v, d) for v in r)
    assert rho == pytest.approx(rho0, rel=2e-3)


def test_pairwise_terms_conserve_momentum_without_walls() -> None:
    # a free cloud (no walls): pressure, viscous and XSPH terms are antisymmetric in (i, j)
    rng = np.random.default_rng(2)
    p = SchemeParams()
    n = 300
    d = 1e-3 / 15
    x = rng.uniform(0, 1e-3, size=(n, 2))
    v = rng.normal(0, 1e-3, size=(n, 2))
    mass = np.full(n, p.rho0 * d * d)
    rho = p.rho0 * (1 + 0.1 * rng.random(n))
    rho_new, _, a, av, _ = numba_evaluate(x, v, rho, mass, n, d, d, p)
    total = (mass[:, None] * a).sum(0)
    scale = (mass[:, None] * np.abs(a)).sum(0)
    assert np.all(np.abs(total) < 1e-12 * scale)
    total_av = (mass[:, None] * av).sum(0)
    assert np.all(np.abs(total_av) < 1e-12 * (mass[:, None] * np.abs(av)).sum(0))


def test_results_do_not_depend_on_thread_count() -> None:
    p, s = disordered_cavity(n=16, seed=3)
    s.rho[:] = p.rho0
    one = simulate(s, p, steps=30, threads=1, progress=False)
    two = simulate(s, p, steps=30, threads=2, progress=False)
    np.testing.assert_array_equal(one.particles.x, two.particles.x)
    np.testing.assert_array_equal(one.particles.v, two.particles.v)
