"""An independent, brute-force NumPy transcription of FORMULATION's evaluation and leapfrog.

O(N^2) and slow, written from the formulas (not from sphcore.scheme) so that the Numba solver can
be checked against it on small particle sets.
"""

from __future__ import annotations

import numpy as np

from sphcore.schemes.paper.params import PaperParams


def kernel(r: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Cubic spline W and F (grad_i W = F x_ij), zero at and beyond r = 2h."""
    s = 15.0 / (7.0 * np.pi * h * h)
    q = r / h
    w = np.where(q <= 1, s * (2 / 3 - q**2 + q**3 / 2), np.where(q < 2, s * (2 - q) ** 3 / 6, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(q <= 1, s * (-2 + 1.5 * q) / h**2,
                     np.where(q < 2, -s * (2 - q) ** 2 / (2 * h * r), 0))
    return w, f


def evaluate(x, v, rho_prev, mass, nf, h, spacing, p: PaperParams):
    """(rho, pressure, a, av, de) of one evaluation at (x, v) with walls at indices >= nf."""
    n = x.shape[0]
    rho_old = rho_prev.copy()
    rho_old[nf:] = p.rho0
    dx = x[:, None, :] - x[None, :, :]
    r = np.sqrt((dx**2).sum(-1))
    pair = (r < 2 * h) & ~np.eye(n, dtype=bool)
    w, f = kernel(r, h)
    w = np.where(pair, w, 0.0)
    grad = np.where(pair[..., None], f[..., None] * dx, 0.0)
    w0 = 15.0 / (7.0 * np.pi * h * h) * 2 / 3
    rho = (mass * w0 + (w * mass[None, :]).sum(1)) / (
        mass / rho_old * w0 + (w * (mass / rho_old)[None, :]).sum(1))
    pr = p.sound_speed**2 * rho
    vji = v[None, :, :] - v[:, None, :]
    vol = (mass / rho)[None, :]
    div = (vji * grad).sum(-1)
    exx = (vol * (2 * vji[..., 0] * grad[..., 0] - 2 / 3 * div)).sum(1)
    eyy = (vol * (2 * vji[..., 1] * grad[..., 1] - 2 / 3 * div)).sum(1)
    exy = (vol * (vji[..., 0] * grad[..., 1] + vji[..., 1] * grad[..., 0])).sum(1)
    tau = p.eta * np.stack([[exx, exy], [exy, eyy]])  # (2, 2, n): tau[a, b, i]
    tr = tau / rho**2
    pp = pr / rho**2
    mj = mass[None, :]
    a = np.zeros((n, 2))
    for al in range(2):
        press = -(pp[:, None] + pp[None, :]) * grad[..., al]
        visc = sum((tr[al, be][:, None] + tr[al, be][None, :]) * grad[..., be] for be in range(2))
        a[:, al] = (mj * (press + visc)).sum(1)
    r0 = p.wall_r0_factor * spacing
    wall = np.zeros((n, n), dtype=bool)
    wall[:nf, nf:] = r[:nf, nf:] < r0
    with np.errstate(divide="ignore", invalid="ignore"):
        lj = np.where(wall, p.wall_strength * ((r0 / r) ** p.wall_p1 - (r0 / r) ** p.wall_p2)
                      / r**2, 0.0)
    a += (lj[..., None] * dx).sum(1)
    av = p.xsph_eps * ((2 * mj / (rho[:, None] + rho[None, :]) * w)[..., None] * vji).sum(1)
    vij = -vji
    de = 0.5 * (mj * (pp[:, None] + pp[None, :]) * (vij * grad).sum(-1)).sum(1) + \
        p.eta / (2 * rho) * (exx**2 + 2 * exy**2 + eyy**2)
    return rho, pr, a, av, de


def leapfrog(x0, v0, mass, nf, h, spacing, p: PaperParams, steps: int):
    """The book's leapfrog as FORMULATION states it; returns (x, v, rho, e) after ``steps``."""
    x = x0.copy()
    v = v0.copy()
    rho = np.full(x.shape[0], p.rho0)
    e = np.full(x.shape[0], p.e0)
    a_prev = None
    for s in range(1, steps + 1):
        vv = v.copy()
        if s > 1:
            vv[:nf] = v[:nf] + 0.5 * p.dt * a_prev[:nf]
        rho, _, a, av, de = evaluate(x, vv, rho, mass, nf, h, spacing, p)
        kick = 0.5 * p.dt if s == 1 else p.dt
        v[:nf] = v[:nf] + kick * a[:nf] + av[:nf]
        e[:nf] = e[:nf] + kick * de[:nf]
        x[:nf] = x[:nf] + p.dt * v[:nf]
        a_prev = a
    return x, v, rho, e
