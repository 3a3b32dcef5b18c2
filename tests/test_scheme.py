"""The Numba scheme against an independent brute-force transcription of FORMULATION, plus the
physical facts the equations must satisfy."""

from __future__ import annotations

import numpy as np
import pytest
from scheme_transcription import evaluate as np_evaluate
from scheme_transcription import leapfrog as np_leapfrog

from sphcore.cavity.case import cavity_particles
from sphcore.cavity.layouts import fluid_layout
from sphcore.params import CaseSpec
from sphcore.schemes.paper import scheme as paper
from sphcore.schemes.paper.equations import PaperConstants, evaluate, new_scratch
from sphcore.schemes.paper.params import PaperParams
from sphcore.solver.loop import simulate as run_scheme
from sphcore.solver.neighbours import new_pair_rows, new_verlet_rows


def simulate(state, params, **kwargs):
    return run_scheme(state, paper, params, **kwargs)


def numba_evaluate(x, v, rho, mass, nf, h, spacing, p: PaperParams):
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


def numba_strain_rate(x, v, rho, mass, nf, h, spacing, p: PaperParams) -> np.ndarray:
    """The strain rate eps (N, 3: xx, xy, yy) [1/s] of one evaluation of the solver."""
    n = x.shape[0]
    eps = np.zeros((n, 3))
    k = PaperConstants(nf, h, p.rho0, p.sound_speed, p.eta, p.wall_r0_factor * spacing,
                       p.wall_strength, p.wall_p1, p.wall_p2, p.xsph_eps, p.length, p.dt)
    evaluate(k, x, v, rho.copy(), np.zeros(n), mass, new_verlet_rows(n, 32),
             new_pair_rows(n, 32), new_scratch(n), np.zeros((n, 2)), np.zeros((n, 2)),
             np.zeros(n), eps)
    return eps


def disordered_cavity(n: int = 10, seed: int = 0, wall_gap: float = 0.3):
    """A jittered cavity with random velocities, non-uniform old densities and one fluid
    particle inside the wall-force range, so that every term is exercised."""
    p = PaperParams()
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
        p = PaperParams()
        s = cavity_particles(fluid_layout(CaseSpec(dist, 20, seed=4), p.length), 20, p)
        rho, pr, *_ = numba_evaluate(s.x, s.v, s.rho, s.mass, s.n_fluid, s.h, s.spacing, p)
        np.testing.assert_allclose(rho, p.rho0, rtol=1e-13)
        np.testing.assert_allclose(pr, p.sound_speed**2 * p.rho0, rtol=1e-13)


def regular_cavity(n: int = 20):
    """The regular n^2 lattice with its walls, and a mask of the fluid particles whose kernel
    support (2h) reaches no wall: every neighbour is a lattice particle, placed symmetrically."""
    p = PaperParams()
    s = cavity_particles(fluid_layout(CaseSpec("regular", n), p.length), n, p)
    xf = s.x[: s.n_fluid]
    gap = np.minimum(xf, p.length - xf).min(axis=1)
    interior = gap > 2 * s.h * (1 + 1e-9)
    assert interior.sum() == (n - 4) ** 2
    return p, s, interior


def test_regular_lattice_density_reproduces_a_linear_specific_volume() -> None:
    """FORMULATION's normalised summation with equal masses is a kernel-weighted harmonic mean
    of the old densities: rho_i = sum_j W_ij / sum_j W_ij / rho_j^old (self included). On the
    regular lattice the weights are point-symmetric about every interior particle, so
    sum_j W_ij (x_j - x_i) = 0 and a specific volume 1/rho^old that is LINEAR in x comes back
    exactly: rho_new = rho_old there, to round-off, whatever the gradient. (A uniform
    rho^old != rho0 is the special case of zero gradient.)"""
    p, s, interior = regular_cavity()
    nf = s.n_fluid
    xi = s.x[:nf] / p.length - 0.5
    for gx, gy in ((0.0, 0.0), (0.2, -0.1), (-0.05, 0.3)):
        rho_old = s.rho.copy()
        rho_old[:nf] = 1.03 * p.rho0 / (1.0 + gx * xi[:, 0] + gy * xi[:, 1])
        rho, pr, *_ = numba_evaluate(s.x, s.v, rho_old, s.mass, nf, s.h, s.spacing, p)
        np.testing.assert_allclose(rho[:nf][interior], rho_old[:nf][interior], rtol=1e-13,
                                   atol=0, err_msg=f"gradient ({gx}, {gy})")
        # the equation of state of the new density, p = c^2 rho, no reference pressure
        np.testing.assert_allclose(pr[:nf], p.sound_speed**2 * rho[:nf], rtol=1e-14)
        # every particle, walls included (reset to rho0 first), gets a weighted harmonic mean
        # of the old densities it sees: never outside their range
        lo, hi = min(p.rho0, rho_old[:nf].min()), max(p.rho0, rho_old[:nf].max())
        assert np.all(rho >= lo * (1 - 1e-14)) and np.all(rho <= hi * (1 + 1e-14))


def test_regular_lattice_density_of_one_perturbed_particle() -> None:
    """One interior particle i carries rho_old = 2 rho0, all others rho0. With the cubic spline
    of FORMULATION (sigma = 15/(7 pi h^2); W(0) = 2 sigma/3, W(Delta) = sigma/6,
    W(sqrt2 Delta) = sigma (2 - sqrt2)^3/6, zero from 2 Delta on, h = Delta) the sums over an
    interior lattice particle's support are S = W(0) + 4 W(Delta) + 4 W(sqrt2 Delta) and:
      rho_i = rho0 S / (S - W(0)/2)                       (its own weight, self term included)
      rho_j = rho0 S / (S - W(r_ij)/2) for the 8 neighbours at Delta and sqrt2 Delta,
    and every other density stays rho0. The normalised summation never needs the lattice
    quadrature sum_j W_ij Delta^2 = 1 - 8.6e-4: it cancels."""
    p, s, _ = regular_cavity()
    nf = s.n_fluid
    # the particle at (10.5, 10.5) Delta: it and its 8 neighbours see no wall
    i = int(np.argmin(((s.x[:nf] - 10.5 * s.spacing) ** 2).sum(axis=1)))
    rho_old = s.rho.copy()
    rho_old[i] = 2 * p.rho0
    rho, *_ = numba_evaluate(s.x, s.v, rho_old, s.mass, nf, s.h, s.spacing, p)
    sigma = 15 / (7 * np.pi * s.h**2)
    w = {0: 2 * sigma / 3, 1: sigma / 6, 2: sigma * (2 - np.sqrt(2)) ** 3 / 6}
    total = w[0] + 4 * w[1] + 4 * w[2]
    d2 = np.round(((s.x - s.x[i]) ** 2).sum(axis=1) / s.spacing**2).astype(int)
    want = np.full(s.n_total, p.rho0)
    want[i] = p.rho0 * total / (total - w[0] / 2)
    for k in (1, 2):
        assert (d2 == k).sum() == 4
        want[d2 == k] = p.rho0 * total / (total - w[k] / 2)
    np.testing.assert_allclose(rho, want, rtol=1e-13, atol=0)
    # a heavier particle raises its neighbourhood's density, most its own, never beyond 2 rho0
    assert p.rho0 < want[d2 == 2][0] < want[d2 == 1][0] < want[i] < 2 * p.rho0


def lattice_gradient_moment() -> float:
    """mu = -(1/2) sum_j Delta^2 F(r_j) r_j^2 over the neighbours of a lattice particle, from
    FORMULATION's cubic-spline gradient grad_i W = F x_ij with h = Delta: F = sigma(-2 + 3q/2)/h^2
    at q = 1 (4 neighbours at Delta), F = -sigma (2 - q)^2 / (2 h r) at q = sqrt2 (4 diagonal
    neighbours); nothing from 2 Delta on. The lattice quadrature of the exact moment 1."""
    sigma_d2 = 15 / (7 * np.pi)  # sigma Delta^2 with h = Delta
    f1 = sigma_d2 * (-2 + 1.5)  # F Delta^4 at r = Delta
    q = np.sqrt(2)
    f2 = -sigma_d2 * (2 - q) ** 2 / (2 * q)  # F Delta^4 at r = sqrt2 Delta
    return -0.5 * (4 * f1 * 1 + 4 * f2 * 2)


@pytest.mark.parametrize("grad", [
    [[0.0, 1.0], [0.0, 0.0]],  # simple shear
    [[1.0, 0.0], [0.0, 1.0]],  # pure dilatation
    [[0.3, 0.7], [-0.2, 0.5]],  # general
    [[0.0, -1.0], [1.0, 0.0]],  # rigid rotation: no strain rate at all
])
def test_strain_rate_of_a_linear_velocity_field_on_the_lattice(grad) -> None:
    """For v = G x on the regular lattice, FORMULATION's strain rate
    eps^ab = sum_j (m_j/rho_j)[v_ji^a d_bW + v_ji^b d_aW - (2/3) delta^ab v_ji.grad W] is, at a
    particle whose support reaches no wall, exactly mu (G + G^T - (2/3) tr(G) I) with mu the
    lattice moment of the kernel gradient (point symmetry of the lattice: sum_j x_ij^a x_ij^b F
    is isotropic). The 2/3 is the book's 3-D factor, kept in 2-D: a dilatation G = a I gives
    eps_xx = eps_yy = (2/3) mu a, not the 0 of the 2-D deviatoric (factor 1)."""
    p, s, interior = regular_cavity()
    nf = s.n_fluid
    g = np.array(grad) * 1.0  # [1/s]; velocities G x stay below 1e-3 m/s
    v = s.x @ g.T
    v -= v[:nf].mean(axis=0)  # a uniform offset changes no difference v_j - v_i
    eps = numba_strain_rate(s.x, v, s.rho, s.mass, nf, s.h, s.spacing, p)[:nf][interior]
    mu = lattice_gradient_moment()
    assert mu == pytest.approx(1.0, abs=0.02)  # 1.0131: the quadrature of an exact 1
    tr = np.trace(g)
    want = mu * np.array([2 * g[0, 0] - 2 / 3 * tr, g[0, 1] + g[1, 0], 2 * g[1, 1] - 2 / 3 * tr])
    np.testing.assert_allclose(eps, np.tile(want, (eps.shape[0], 1)), rtol=0, atol=1e-12)


def test_pairwise_terms_conserve_momentum_without_walls() -> None:
    # a free cloud (no walls): pressure, viscous and XSPH terms are antisymmetric in (i, j)
    rng = np.random.default_rng(2)
    p = PaperParams()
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
