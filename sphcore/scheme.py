"""The SPH equations of the paper's solver (Liu & Liu's shear-cavity code), as Numba kernels.

Every loop is a gather loop: particle i sums over its own neighbour row and writes only its own
entries, so results do not depend on the thread count. Notation as in docs/formulation.md:
x_ij = x_i - x_j, v_ji = v_j - v_i, grad = gradient with respect to x_i, all SI.

One evaluation (``evaluate``): reset walls (rho0, p = c^2 rho0) -> normalised summation density
-> EOS p = c^2 rho -> strain rate eps -> fluid accelerations (pa_sph = 2 momentum + one-sided
Lennard-Jones wall force), energy rate and the XSPH correction.

Neighbours: Verlet candidate rows (all pairs within 2h + skin, ascending j) are filtered to the
exact r < 2h pairs by the density pass, which stores each pair's W and grad W once; the strain
and force passes then read them back (recomputing the kernel there costs several times more
than the memory traffic). Every sum runs over the r < 2h pairs in ascending j.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .kernels import cubic_pair, cubic_sigma, cubic_w
from .neighbours import find_neighbours_into

SKIN = 0.15  # Verlet skin in units of h: candidates within 2h + skin, rebuilt after skin/2


@njit(cache=True, parallel=True)
def summation_density(x, cand, ncand, h, n_fluid, mass, vol_old, rho_new, dmin,
                      nbr, cnt, w, gx, gy):
    """Normalised summation density [kg/m^3] for fluid and walls alike:
    rho_i = (m_i W_ii + sum m_j W_ij) / ((m_i/rho_i) W_ii + sum (m_j/rho_j) W_ij), with the
    densities of the previous evaluation (vol_old = m/rho_old).

    Also filters the candidate rows to the pairs with r < 2h, storing j, W_ij [1/m^2] and
    grad_i W_ij [1/m^3] in (nbr, cnt, w, gx, gy), and each fluid particle's nearest fluid
    neighbour within 2h [m] (inf if none) in dmin.
    """
    radius = 2.0 * h
    inv_h = 1.0 / h
    sigma = cubic_sigma(h)
    w0 = cubic_w(0.0, h)
    for i in prange(x.shape[0]):
        num = mass[i] * w0
        den = vol_old[i] * w0
        near = math.inf
        xi = x[i, 0]
        yi = x[i, 1]
        k = 0
        for c in range(ncand[i]):
            j = cand[i, c]
            dx = xi - x[j, 0]
            dy = yi - x[j, 1]
            r = math.sqrt(dx * dx + dy * dy)
            wij, f = cubic_pair(r, radius, inv_h, sigma)
            num += mass[j] * wij
            den += vol_old[j] * wij
            near = min(near, r if (j < n_fluid and r < radius) else math.inf)
            # branch-free compaction: always write, advance only for a real pair
            nbr[i, k] = j
            w[i, k] = wij
            gx[i, k] = f * dx
            gy[i, k] = f * dy
            k += r < radius
        cnt[i] = k
        rho_new[i] = num / den
        dmin[i] = near


@njit(cache=True, parallel=True)
def strain_rate(nbr, cnt, gx, gy, vol, v, eps):
    """eps_i^ab = sum (m_j/rho_j)[v_ji^a d_b W + v_ji^b d_a W - 2/3 delta^ab v_ji.grad W] [1/s].

    vol = m/rho with the new densities. The -2/3 (3-D deviatoric) factor is the book's, kept in
    2-D. eps columns: xx, xy, yy.
    """
    for i in prange(nbr.shape[0]):
        exx = 0.0
        exy = 0.0
        eyy = 0.0
        vxi = v[i, 0]
        vyi = v[i, 1]
        for k in range(cnt[i]):
            j = nbr[i, k]
            wx = gx[i, k]
            wy = gy[i, k]
            g = vol[j]
            dvx = v[j, 0] - vxi
            dvy = v[j, 1] - vyi
            div = dvx * wx + dvy * wy
            exx += g * (2.0 * dvx * wx - 2.0 / 3.0 * div)
            exy += g * (dvx * wy + dvy * wx)
            eyy += g * (2.0 * dvy * wy - 2.0 / 3.0 * div)
        eps[i, 0] = exx
        eps[i, 1] = exy
        eps[i, 2] = eyy


@njit(cache=True, parallel=True)
def fluid_rates(n_fluid, x, v, rho, pr2, tr2, eps, eta, mass, nbr, cnt, w, gx, gy,
                r0, wall_d, p1, p2, xsph_eps, a, av, de):
    """dv/dt [m/s^2], XSPH increment av [m/s] and de/dt [J/(kg s)] of the fluid particles.

    With pr2 = p/rho^2 and tr2 = tau/rho^2 (tau = eta eps; columns xx, xy, yy) per particle:
    dv_i/dt = sum m_j [-(pr2_i + pr2_j) grad W + (tr2_i + tr2_j).grad W]
              + sum_{walls, r < r0} D [(r0/r)^p1 - (r0/r)^p2] x_ij / r^2;
    av_i = xsph_eps sum 2 m_j / (rho_i + rho_j) (v_j - v_i) W_ij;
    de_i/dt = 1/2 sum m_j (pr2_i + pr2_j) v_ij.grad W + eta/(2 rho_i) eps_i : eps_i.
    """
    for i in prange(n_fluid):
        ax = 0.0
        ay = 0.0
        sx = 0.0
        sy = 0.0
        he = 0.0
        for k in range(cnt[i]):
            j = nbr[i, k]
            wx = gx[i, k]
            wy = gy[i, k]
            pp = pr2[i] + pr2[j]
            txx = tr2[i, 0] + tr2[j, 0]
            txy = tr2[i, 1] + tr2[j, 1]
            tyy = tr2[i, 2] + tr2[j, 2]
            m = mass[j]
            ax += m * (-pp * wx + txx * wx + txy * wy)
            ay += m * (-pp * wy + txy * wx + tyy * wy)
            dvx = v[i, 0] - v[j, 0]
            dvy = v[i, 1] - v[j, 1]
            he += m * pp * (dvx * wx + dvy * wy)
            cx = 2.0 * m / (rho[i] + rho[j]) * w[i, k]
            sx -= cx * dvx
            sy -= cx * dvy
            if j >= n_fluid:
                dx = x[i, 0] - x[j, 0]
                dy = x[i, 1] - x[j, 1]
                r = math.sqrt(dx * dx + dy * dy)
                if r < r0:
                    q = r0 / r
                    fw = wall_d * (q**p1 - q**p2) / (r * r)
                    ax += fw * dx
                    ay += fw * dy
        a[i, 0] = ax
        a[i, 1] = ay
        av[i, 0] = xsph_eps * sx
        av[i, 1] = xsph_eps * sy
        ee = eps[i, 0] ** 2 + 2.0 * eps[i, 1] ** 2 + eps[i, 2] ** 2
        de[i] = 0.5 * he + eta / (2.0 * rho[i]) * ee


@njit(cache=True)
def new_workspace(x: np.ndarray, cap: int):
    """Arrays reused from step to step: Verlet rows (cand (N, cap) int32, ncand, xref (N, 2),
    dist scratch (N, cap)), pair rows (nbr (N, cap) int32, cnt, w, gx, gy) and per-particle
    scratch (N, 6). xref = nan forces a build."""
    n = x.shape[0]
    shape = (n, cap)
    return (np.empty(shape, np.int32), np.zeros(n, np.int64), np.full((n, 2), np.nan),
            np.empty(shape), np.empty(shape, np.int32), np.zeros(n, np.int64), np.empty(shape),
            np.empty(shape), np.empty(shape), np.empty((n, 6)))


@njit(cache=True)
def _candidates(x, n_fluid, h, ws):
    """(Re)build the Verlet rows when a fluid particle moved more than skin/2 since the last
    build, so that they always hold every pair closer than 2h."""
    cand, ncand, xref, dist = ws[0], ws[1], ws[2], ws[3]
    skin = SKIN * h
    moved = 0.0
    for i in range(n_fluid):
        d2 = (x[i, 0] - xref[i, 0]) ** 2 + (x[i, 1] - xref[i, 1]) ** 2
        if not d2 <= moved:  # also true for nan (never built)
            moved = d2
    if math.sqrt(moved) < 0.5 * skin:
        return ws
    nt = x.shape[0]
    lo = 0.0
    hi = 0.0
    for i in range(nt):
        lo = min(lo, x[i, 0], x[i, 1])
        hi = max(hi, x[i, 0], x[i, 1])
    need = find_neighbours_into(x, 2.0 * h + skin, lo, hi, cand, dist, ncand)
    if need > cand.shape[1]:
        ws = new_workspace(x, need + 8)
        cand, ncand, xref, dist = ws[0], ws[1], ws[2], ws[3]
        find_neighbours_into(x, 2.0 * h + skin, lo, hi, cand, dist, ncand)
    xref[:, :] = x
    return ws


@njit(cache=True)
def evaluate(x, v, rho, p, mass, n_fluid, h, rho0, c, eta, r0, wall_d, p1, p2, xsph_eps, ws,
             a, av, de, eps):
    """One full evaluation at (x, v); updates rho and p in place, fills a, av, de, eps.

    Walls reset (rho0, p = c^2 rho0) -> density -> EOS for all -> strain rate -> fluid rates.
    ``ws`` is a workspace from ``new_workspace``; returns (the workspace, possibly enlarged,
    and the minimum fluid-fluid distance [m]).
    """
    nt = x.shape[0]
    for i in range(n_fluid, nt):
        rho[i] = rho0
        p[i] = c * c * rho0
    ws = _candidates(x, n_fluid, h, ws)
    cand, ncand, _, _, nbr, cnt, w, gx, gy, scratch = ws
    vol = scratch[:, 0]
    pr2 = scratch[:, 1]
    tr2 = scratch[:, 2:5]
    dmin = scratch[:, 5]
    for i in range(nt):
        vol[i] = mass[i] / rho[i]
    summation_density(x, cand, ncand, h, n_fluid, mass, vol, rho, dmin, nbr, cnt, w, gx, gy)
    for i in range(nt):
        p[i] = c * c * rho[i]
        vol[i] = mass[i] / rho[i]
    strain_rate(nbr, cnt, gx, gy, vol, v, eps)
    for i in range(nt):
        pr2[i] = p[i] / rho[i] ** 2
        for q in range(3):
            tr2[i, q] = eta * eps[i, q] / rho[i] ** 2
    fluid_rates(n_fluid, x, v, rho, pr2, tr2, eps, eta, mass, nbr, cnt, w, gx, gy,
                r0, wall_d, p1, p2, xsph_eps, a, av, de)
    return ws, dmin[:n_fluid].min()
