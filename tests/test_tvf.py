"""The `tvf` scheme against docs/schemes/tvf.md: the quintic kernel, lattice equilibrium with
four wall layers, an independent NumPy transcription (tests/tvf_transcription.py), conservation,
thread independence and a spun-up cavity vortex."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tvf_transcription import evaluate as np_evaluate
from tvf_transcription import kdk_steps as np_kdk
from tvf_transcription import quintic_w as np_quintic_w

from sphcore.cavity.case import cavity_particles
from sphcore.cavity.layouts import fluid_layout, regular_layout
from sphcore.params import CaseSpec
from sphcore.schemes.tvf import scheme as tvf
from sphcore.schemes.tvf.equations import TVFConstants, evaluate
from sphcore.schemes.tvf.params import TVFParams
from sphcore.solver.kernels import quintic_dwdr, quintic_pair, quintic_sigma, quintic_w
from sphcore.solver.loop import simulate
from sphcore.solver.neighbours import new_pair_rows, new_verlet_rows

# Re = 1 would need tiny steps; these tests use L = U = rho0 = 1, nu = 0.01 (Re = 100)
UNIT = dict(length=1.0, lid_speed=1.0, rho0=1.0, eta=0.01)


def test_quintic_integrates_to_one_with_support_3h() -> None:
    h = 0.37
    r = np.linspace(0.0, 3.0 * h, 200001)
    w = np.array([quintic_w(v, h) for v in r])
    integral = np.sum(0.5 * (w[1:] * r[1:] + w[:-1] * r[:-1]) * np.diff(r)) * 2.0 * math.pi
    assert integral == pytest.approx(1.0, abs=1e-8)
    # zero from 3h on (3h/h may round just below 3, leaving W ~ 1e-79)
    assert quintic_w(3.0 * h, h) < 1e-60 * quintic_w(0.0, h)
    assert quintic_w(3.0 * h * (1 + 1e-12), h) == 0.0 and quintic_w(3.5 * h, h) == 0.0
    assert quintic_w(0.0, h) == pytest.approx(66.0 * quintic_sigma(h))


def test_quintic_gradient_equals_finite_differences() -> None:
    h = 0.5
    for r in np.linspace(0.01, 1.49, 37):
        fd = (quintic_w(r + 1e-6, h) - quintic_w(r - 1e-6, h)) / 2e-6
        assert quintic_dwdr(r, h) == pytest.approx(fd, rel=1e-6, abs=1e-9)
        w, f = quintic_pair(r, 3 * h, 1 / h, quintic_sigma(h))
        assert w == pytest.approx(quintic_w(r, h), rel=1e-13)
        assert f * r == pytest.approx(quintic_dwdr(r, h), rel=1e-12)  # grad W = W'(r) x_ij / r
    assert quintic_pair(0.0, 3 * h, 1 / h, quintic_sigma(h)) == (0.0, 0.0)  # no direction


def numba_evaluate(fluid_x, fluid_u, fluid_ut, wall_x, wall_u, params: TVFParams, n: int):
    """One compiled evaluation of the arrays given (fluid first, then walls)."""
    x = np.ascontiguousarray(np.vstack([fluid_x, wall_x]))
    u = np.vstack([fluid_u, wall_u])
    ut = np.vstack([fluid_ut, wall_u])
    nf = fluid_x.shape[0]
    nt = x.shape[0]
    h = params.length / n
    c0 = params.c0(n)
    k = TVFConstants(nf, h, params.rho0 * h * h, params.rho0, params.nu, c0,
                     params.rho0 * c0 * c0, params.p_background(n), params.viscous_eps,
                     params.length, 1.0, 4 * h)
    rho = np.full(nt, params.rho0)
    p = np.zeros(nt)
    vol = np.zeros(nt)
    ghost = np.zeros((nt, 2))
    a = np.zeros((nt, 2))
    ab = np.zeros((nt, 2))
    stress = np.zeros((nt, 4))
    # deliberately small rows: they must grow
    rows, pairs, _ = evaluate(k, x, u, ut, u, rho, p, new_verlet_rows(nt, 4),
                              new_pair_rows(nt, 4), vol, np.zeros(nt), ghost, stress, a, ab)
    return dict(V=vol, rho=rho[:nf], p=p[:nf], p_wall=p[nf:], rho_wall=rho[nf:],
                u_ghost=ghost[nf:], a=a[:nf], ab=ab[:nf],
                all=dict(k=k, x=x, u=u, vol=vol, rho=rho, p=p, ghost=ghost, stress=stress,
                         pairs=pairs, start=rows.start, width=rows.grid.shape[1]))


def lattice(n: int, params: TVFParams):
    parts = cavity_particles(regular_layout(n, params.length), n, params)
    nf = parts.n_fluid
    return parts, parts.x[:nf], parts.x[nf:], parts.v[nf:]


def test_lattice_is_an_equilibrium_with_four_wall_layers() -> None:
    n = 12
    params = TVFParams(**UNIT)
    parts, fx, wx, wv = lattice(n, params)
    assert wx.shape == (16 * n + 64, 2)
    zero = np.zeros_like(fx)
    got = numba_evaluate(fx, zero, zero, wx, wv, params, n)
    # docs/schemes/tvf.md: the lattice summation is 1 + 6.3e-5
    np.testing.assert_allclose(got["rho"] / params.rho0 - 1.0, 6.3e-5, rtol=0.01)
    # the background-pressure term vanishes on every fluid particle, to round-off
    scale = params.p_background(n) * (params.length / n) / (params.rho0 * (params.length / n) ** 2)
    assert np.abs(got["ab"]).max() < 1e-12 * scale
    # an interior particle has 24 neighbours of non-zero weight (the 4 at exactly 3d excluded)
    d = params.length / n
    centre = np.array([(n // 2 + 0.5) * d] * 2)
    r = np.hypot(*(np.vstack([fx, wx]) - centre).T)
    weights = np.array([quintic_w(v, d) for v in r])
    assert ((weights > 1e-10 * quintic_w(0.0, d)) & (r > 0)).sum() == 24


def disordered(n: int = 8, seed: int = 3):
    params = TVFParams(**UNIT)
    parts = cavity_particles(fluid_layout(CaseSpec("pseudorandom", n, seed=seed), 1.0), n, params)
    rng = np.random.default_rng(seed)
    nf = parts.n_fluid
    u = rng.normal(0.0, 0.3, size=(nf, 2))
    ut = u + rng.normal(0.0, 0.05, size=(nf, 2))
    return params, parts, u, ut


def test_evaluation_matches_the_transcription() -> None:
    n = 8
    params, parts, u, ut = disordered(n)
    nf = parts.n_fluid
    fx, wx, wv = parts.x[:nf], parts.x[nf:], parts.v[nf:]
    h = 1.0 / n
    ref = np_evaluate(fx, u, ut, wx, wv, h=h, mass=h * h, rho0=1.0, nu=0.01, c0=params.c0(n),
                      pb=params.p_background(n))
    got = numba_evaluate(fx, u, ut, wx, wv, params, n)
    for name in ("V", "rho", "p", "a", "ab"):
        scale = np.abs(ref[name]).max()
        np.testing.assert_allclose(got[name], ref[name], rtol=0, atol=1e-12 * scale,
                                   err_msg=name)
    # wall quantities where a wall particle has fluid neighbours of non-negligible weight
    # (pairs at exactly 3h may pass r < 3h in one code and not the other, with W ~ 1e-77)
    seen = np.array([(np_quintic_w(np.hypot(*(fx - w).T), h) > 1e-10 * quintic_w(0.0, h)).any()
                     for w in wx])
    assert seen.sum() > 70  # 77 of the 192 at n = 8: the three inner layers, mostly
    for name in ("p_wall", "rho_wall", "u_ghost"):
        scale = np.abs(ref[name][seen]).max()
        np.testing.assert_allclose(got[name][seen], ref[name][seen], rtol=0,
                                   atol=1e-10 * scale, err_msg=name)


def test_kick_drift_kick_matches_the_transcription() -> None:
    n = 8
    params, parts, _, _ = disordered(n, seed=5)
    params = params.replace(steps=3)
    nf = parts.n_fluid
    h = 1.0 / n
    dt = tvf.resolved_dt(params, n)
    ref = np_kdk(parts.x[:nf], parts.x[nf:], parts.v[nf:], steps=3, dt=dt, h=h, mass=h * h,
                 rho0=1.0, nu=0.01, c0=params.c0(n), pb=params.p_background(n))
    res = simulate(parts, tvf, params, progress=False, snapshot_every=3)
    got = res.particles
    np.testing.assert_allclose(got.x[:nf], ref["x"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(got.v[:nf], ref["u"], rtol=0, atol=1e-12 * np.abs(ref["u"]).max())
    np.testing.assert_allclose(res.snapshots[-1][1]["transport_velocity"], ref["ut"], rtol=0,
                               atol=1e-12 * np.abs(ref["ut"]).max())
    np.testing.assert_allclose(got.rho[:nf], ref["rho"], rtol=1e-13)


def test_acceleration_sums_are_those_of_the_one_loop_form() -> None:
    """The acceleration pass splits each row into loops (terms then sums, or the divisions
    then the rest: solver.row_blocks; a wall pair's stress term is +0.0). Bit for bit, its
    sums are those of one plain loop: for each j in ascending order, pressure, background,
    then viscosity (fluid j) or no slip (wall j), then the artificial stress (fluid j), each
    term as written in docs/schemes/tvf.md."""
    n = 8
    params, parts, u, ut = disordered(n)
    nf = parts.n_fluid
    got = numba_evaluate(parts.x[:nf], u, ut, parts.x[nf:], parts.v[nf:], params, n)
    e = got["all"]
    k, x, uu, vol, rho, p, ghost, s = (e[name] for name in
                                       ("k", "x", "u", "vol", "rho", "p", "ghost", "stress"))
    nbr, cnt, _, f = e["pairs"]
    start = e["start"]
    eps_h2 = k.viscous_eps * k.h * k.h
    walls_seen = 0
    for i in range(nf):
        ax = ay = bx = by = 0.0
        for c in range(cnt[i]):
            j = int(nbr[start[i] + c])
            fc = f[start[i] + c]
            dx, dy = x[i, 0] - x[j, 0], x[i, 1] - x[j, 1]
            wx, wy = fc * dx, fc * dy
            g = (vol[i] * vol[i] + vol[j] * vol[j]) / k.mass
            inv = 1.0 / (rho[i] + rho[j])
            pt = (rho[j] * p[i] + rho[i] * p[j]) * inv
            eta = 2.0 * k.nu * rho[i] * rho[j] * inv
            ax -= g * pt * wx
            ay -= g * pt * wy
            bx -= g * wx
            by -= g * wy
            gv = g * (eta * (dx * wx + dy * wy) / (dx * dx + dy * dy + eps_h2))
            if j < nf:
                ax += gv * (uu[i, 0] - uu[j, 0])
                ay += gv * (uu[i, 1] - uu[j, 1])
                ax += 0.5 * g * ((s[i, 0] + s[j, 0]) * wx + (s[i, 1] + s[j, 1]) * wy)
                ay += 0.5 * g * ((s[i, 2] + s[j, 2]) * wx + (s[i, 3] + s[j, 3]) * wy)
            else:
                walls_seen += 1
                ax += gv * (uu[i, 0] - ghost[j, 0])
                ay += gv * (uu[i, 1] - ghost[j, 1])
        assert (ax, ay) == tuple(got["a"][i]), i
        assert (k.pb * bx, k.pb * by) == tuple(got["ab"][i]), i
    assert walls_seen > 100  # the rows next to the walls take the wall branch


def test_fluid_pair_terms_conserve_momentum() -> None:
    # a free cloud, no walls: pressure, viscous, artificial-stress and background terms are all
    # antisymmetric in (i, j) with equal masses, so the total force vanishes
    rng = np.random.default_rng(7)
    params = TVFParams(**UNIT)
    n = 12
    fx = rng.uniform(0.0, 1.0, size=(n * n, 2))
    u = rng.normal(0.0, 1.0, size=(n * n, 2))
    ut = u + rng.normal(0.0, 0.1, size=(n * n, 2))
    got = numba_evaluate(fx, u, ut, np.zeros((0, 2)), np.zeros((0, 2)), params, n)
    for name in ("a", "ab"):
        assert np.all(np.abs(got[name].sum(0)) < 1e-12 * np.abs(got[name]).sum(0)), name


def test_results_do_not_depend_on_thread_count() -> None:
    params = TVFParams(**UNIT, steps=40)
    parts = cavity_particles(fluid_layout(CaseSpec("random", 16, seed=2), 1.0), 16, params)
    one = simulate(parts, tvf, params, threads=1, progress=False)
    two = simulate(parts, tvf, params, threads=2, progress=False)
    np.testing.assert_array_equal(one.particles.x, two.particles.x)
    np.testing.assert_array_equal(one.particles.v, two.particles.v)


def test_re100_run_spins_up_one_clockwise_vortex() -> None:
    n = 20
    params = TVFParams(**UNIT, t_end=3.0)
    parts = cavity_particles(regular_layout(n, 1.0), n, params)
    res = simulate(parts, tvf, params, progress=False)
    assert res.status == "complete"
    x, u = res.particles.x[:n * n], res.particles.v[:n * n]
    central = np.abs(x[:, 0] - 0.5) < 0.06
    assert u[central & (x[:, 1] > 0.85), 0].mean() > 0.2  # dragged along by the lid
    assert u[central & (x[:, 1] > 0.2) & (x[:, 1] < 0.45), 0].max() < -0.05  # return flow
    middle = np.abs(x[:, 1] - 0.5) < 0.06
    # clockwise: up along the left wall, down along the right one
    assert u[middle & (x[:, 0] < 0.3), 1].mean() > 0 > u[middle & (x[:, 0] > 0.7), 1].mean()
    assert res.history["fluid_in_walls"].max() == 0
