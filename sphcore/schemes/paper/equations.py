"""The paper's SPH equations (Liu & Liu's shear-cavity code, docs/schemes/paper.md), as Numba
passes composed from one small inline function per equation; ``evaluate`` is one evaluation
and schemes/paper_stepping.py the leapfrog around it (the time levels are set out in
schemes/paper.py).

Every loop is a gather loop: particle i sums over its own pair row and writes only its own
entries, so results do not depend on the thread count. Notation as in docs/schemes/paper.md:
x_ij = x_i - x_j, v_ji = v_j - v_i, grad = gradient with respect to x_i, all SI.

Neighbours: Verlet candidate rows (solver.neighbours) are filtered to the exact r < 2h pairs by
the density pass, which stores each pair's W and F (grad W = F x_ij) once (PairRows); the
strain and force passes read them back and form grad W from the separation (recomputing the
kernel there costs several times more than the memory traffic). Every sum runs over the
r < 2h pairs in ascending j.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from sphcore.solver.kernels import cubic_pair, cubic_sigma, cubic_w
from sphcore.solver.neighbours import new_pair_rows, refresh_verlet_rows, row_width
from sphcore.solver.particle_loops import minimum_of, minimum_of_serial, serial_twin
from sphcore.solver.row_blocks import (
    ROW_BLOCK,
    block_end,
    counted_distance,
    entry,
    kernel_row,
    n_blocks,
    nearest_or_inf,
    row_scratch,
)

SKIN = 0.15  # Verlet skin in units of h: candidates within 2h + skin (solver.neighbours)

# The constants of one run (SI); a namedtuple so the compiled loops take them by name.
PaperConstants = namedtuple("PaperConstants", [
    "n_fluid", "h", "rho0", "c", "eta", "r0", "wall_d", "p1", "p2", "xsph_eps", "length", "dt"])


# --- one function per equation (docs/schemes/paper.md, section named in each docstring) -------

@njit(cache=True, inline="always")
def wall_reset(rho0: float, c: float) -> tuple[float, float]:
    """Particles: walls get rho = rho0 and p = c^2 rho0 before every evaluation."""
    return rho0, c * c * rho0


@njit(cache=True, inline="always")
def equation_of_state(c: float, rho: float) -> float:
    """Equation of state: p = c^2 rho [Pa], no reference pressure subtracted (quirk)."""
    return c * c * rho


@njit(cache=True, inline="always")
def strain_rate_pair(g: float, dvx: float, dvy: float, wx: float, wy: float
                     ) -> tuple[float, float, float]:
    """Viscous stress: (m_j/rho_j)[v_ji^a d_b W + v_ji^b d_a W - 2/3 delta^ab v_ji.grad W]
    for one pair (xx, xy, yy), g = m_j/rho_j, dv = v_ji; the 2/3 is the book's (quirk)."""
    div = dvx * wx + dvy * wy
    return (g * (2.0 * dvx * wx - 2.0 / 3.0 * div), g * (dvx * wy + dvy * wx),
            g * (2.0 * dvy * wy - 2.0 / 3.0 * div))


@njit(cache=True, inline="always")
def momentum_pair(m: float, pp: float, txx: float, txy: float, tyy: float, wx: float,
                  wy: float) -> tuple[float, float]:
    """Momentum (pa_sph = 2): m_j [-(p_i/rho_i^2 + p_j/rho_j^2) grad W
    + (tau_i/rho_i^2 + tau_j/rho_j^2) . grad W] for one pair [m/s^2]."""
    return m * (-pp * wx + txx * wx + txy * wy), m * (-pp * wy + txy * wx + tyy * wy)


@njit(cache=True, inline="always")
def energy_pair(m: float, pp: float, dvx: float, dvy: float, wx: float, wy: float) -> float:
    """Energy: m_j (p_i/rho_i^2 + p_j/rho_j^2) v_ij . grad W for one pair (halved by the caller)."""
    return m * pp * (dvx * wx + dvy * wy)


@njit(cache=True, inline="always")
def xsph_weight(m: float, rho_i: float, rho_j: float, wij: float) -> float:
    """XSPH velocity smoothing: 2 m_j / (rho_i + rho_j) W_ij for one pair [1]."""
    return 2.0 * m / (rho_i + rho_j) * wij


@njit(cache=True, inline="always")
def lennard_jones_factor(r: float, r0: float, wall_d: float, p1: int, p2: int) -> float:
    """Wall repulsion: D [(r0/r)^p1 - (r0/r)^p2] / r^2, times x_ij gives a_wall [m/s^2]."""
    q = r0 / r
    return wall_d * (q**p1 - q**p2) / (r * r)


# --- the passes --------------------------------------------------------------------------

@njit(cache=True, parallel=True)
def summation_density(x, cand, ncand, start, width, h, n_fluid, mass, vol_old, sound, rho_new,
                      p, vol_new, dmin, nbr, cnt, w, f):
    """Density (normalised summation) for fluid and walls alike [kg/m^3]:
    rho_i = (m_i W_ii + sum m_j W_ij) / ((m_i/rho_i) W_ii + sum (m_j/rho_j) W_ij), with the
    densities of the previous evaluation (vol_old = m/rho_old); then p_i from the equation of
    state (sound speed ``sound``) and vol_new = m/rho_i for the later passes (own entries
    only: this pass reads neither).

    Also filters the candidate rows (back to back from start; none longer than width) to the
    pairs with r < 2h into the PairRows arrays (nbr, cnt, W_ij [1/m^2], F_ij [1/m^4], in the
    candidates' slots) and stores each fluid particle's nearest fluid
    neighbour within 2h [m] (inf if none) in dmin. (The parallel passes take arrays, not the
    namedtuple: Numba's parfors lost writes to a tuple member's 1-D array, measured.)
    Blocked rows (solver.row_blocks): gather, vectorised kernel, then compaction and sums.
    """
    radius = 2.0 * h
    inv_h = 1.0 / h
    sigma = cubic_sigma(h)
    w0 = cubic_w(0.0, h)
    n = x.shape[0]
    for b in prange(n_blocks(n)):
        dxs = row_scratch(width)
        dys = row_scratch(width)
        rs = row_scratch(width)
        ws = row_scratch(width)
        fs = row_scratch(width)
        for i in range(b * ROW_BLOCK, block_end(b, n)):
            m = ncand[i]
            o = start[i]
            kernel_row(x, cand, o, i, m, cubic_pair, radius, inv_h, sigma, dxs, dys, rs, ws,
                       fs)
            num = mass[i] * w0
            den = vol_old[i] * w0
            near = math.inf
            k = 0
            for c in range(m):
                j = cand[entry(o, c)]
                r = rs[c]
                wij = ws[c]
                num += mass[j] * wij
                den += vol_old[j] * wij
                # branch-free (& rather than the short-circuit `and`): always write, advance
                # only for a real pair; the minimum takes a penalty rather than a ternary
                # (solver.row_blocks)
                near = min(near, counted_distance(r, (j < n_fluid) & (r < radius)))
                q = entry(o, k)
                nbr[q] = j
                w[q] = wij
                f[q] = fs[c]
                k += r < radius
            cnt[i] = k
            rho_new[i] = num / den
            p[i] = equation_of_state(sound, rho_new[i])
            vol_new[i] = mass[i] / rho_new[i]
            dmin[i] = nearest_or_inf(near, radius)


@njit(cache=True, parallel=True)
def strain_rate(x, nbr, cnt, start, width, f, vol, v, eta, rho, p, eps, pr2, tr2):
    """Viscous stress: eps_i^ab summed over the pairs [1/s], vol = m/rho with the new
    densities, grad W = F x_ij; eps columns xx, xy, yy. Then each particle's pr2 = p/rho^2
    and tr2 = tau/rho^2 with tau = eta eps, which the force pass reads for every neighbour.
    Each row in two loops: the pair terms into contiguous scratch (vectorised with gathers),
    then the sums in ascending j: the same bits as one loop, and faster (docs/performance.md)."""
    n = cnt.shape[0]
    for b in prange(n_blocks(n)):
        txx = np.empty(width)
        txy = np.empty(width)
        tyy = np.empty(width)
        for i in range(b * ROW_BLOCK, block_end(b, n)):
            vxi = v[i, 0]
            vyi = v[i, 1]
            xi = x[i, 0]
            yi = x[i, 1]
            m = cnt[i]
            o = start[i]
            for k in range(m):
                q = entry(o, k)
                j = nbr[q]
                fk = f[q]
                txx[k], txy[k], tyy[k] = strain_rate_pair(
                    vol[j], v[j, 0] - vxi, v[j, 1] - vyi, fk * (xi - x[j, 0]),
                    fk * (yi - x[j, 1]))
            exx = 0.0
            exy = 0.0
            eyy = 0.0
            for k in range(m):
                exx += txx[k]
                exy += txy[k]
                eyy += tyy[k]
            eps[i, 0] = exx
            eps[i, 1] = exy
            eps[i, 2] = eyy
            pr2[i] = p[i] / rho[i] ** 2
            for q in range(3):
                tr2[i, q] = eta * eps[i, q] / rho[i] ** 2


@njit(cache=True, parallel=True)
def fluid_rates(k_, x, v, rho, pr2, tr2, eps, mass, nbr, cnt, start, w, f, a, av, de):
    """dv/dt [m/s^2] (momentum + wall repulsion), XSPH increment av [m/s] and de/dt
    [J/(kg s)] of the fluid particles, with pr2 = p/rho^2 and tr2 = tau/rho^2 (tau = eta eps;
    columns xx, xy, yy) per particle; ``k_`` the PaperConstants."""
    n_fluid = k_.n_fluid
    r0 = k_.r0
    for i in prange(n_fluid):
        ax = 0.0
        ay = 0.0
        sx = 0.0
        sy = 0.0
        he = 0.0
        xi = x[i, 0]
        yi = x[i, 1]
        o = start[i]
        for k in range(cnt[i]):
            q = entry(o, k)
            j = nbr[q]
            dx = xi - x[j, 0]
            dy = yi - x[j, 1]
            wx = f[q] * dx
            wy = f[q] * dy
            pp = pr2[i] + pr2[j]
            m = mass[j]
            fx, fy = momentum_pair(m, pp, tr2[i, 0] + tr2[j, 0], tr2[i, 1] + tr2[j, 1],
                                   tr2[i, 2] + tr2[j, 2], wx, wy)
            ax += fx
            ay += fy
            dvx = v[i, 0] - v[j, 0]
            dvy = v[i, 1] - v[j, 1]
            he += energy_pair(m, pp, dvx, dvy, wx, wy)
            cx = xsph_weight(m, rho[i], rho[j], w[q])
            sx -= cx * dvx
            sy -= cx * dvy
            if j >= n_fluid:
                r = math.sqrt(dx * dx + dy * dy)
                if r < r0:
                    fw = lennard_jones_factor(r, r0, k_.wall_d, k_.p1, k_.p2)
                    ax += fw * dx
                    ay += fw * dy
        a[i, 0] = ax
        a[i, 1] = ay
        av[i, 0] = k_.xsph_eps * sx
        av[i, 1] = k_.xsph_eps * sy
        ee = eps[i, 0] ** 2 + 2.0 * eps[i, 1] ** 2 + eps[i, 2] ** 2
        de[i] = 0.5 * he + k_.eta / (2.0 * rho[i]) * ee


@njit(cache=True)
def new_scratch(n: int) -> np.ndarray:
    """Per-particle scratch (7, N), one contiguous row per quantity: m/rho (old), p/rho^2,
    tau/rho^2 (3 rows), nearest distance, m/rho (new). (Columns of an (N, 7) array made
    every gather a strided one: the density, strain and force passes ran slower;
    docs/performance.md.)"""
    return np.empty((7, n))


@njit(cache=True, parallel=True)
def walls_and_volumes(n_fluid, rho0, c, rho, p, mass, vol):
    """Walls get rho0 and c^2 rho0 (wall_reset), then every particle's vol = m/rho [m^2]
    with the densities of the previous evaluation (solver.particle_loops: in parallel)."""
    for i in prange(rho.shape[0]):
        if i >= n_fluid:
            rho[i], p[i] = wall_reset(rho0, c)
        vol[i] = mass[i] / rho[i]


walls_and_volumes_serial = serial_twin(walls_and_volumes)


@njit(cache=True)
def evaluate(k_, x, v, rho, p, mass, rows, pairs, scratch, a, av, de, eps, threaded=True):
    """One full evaluation at (x, v); updates rho and p in place, fills a, av, de, eps.

    Walls reset -> density and EOS for all -> strain rate -> fluid rates. Returns the Verlet
    rows and pair rows (either possibly enlarged) and the minimum fluid-fluid distance [m].
    ``threaded``: the per-particle loops on Numba's threads, else their serial twins
    (solver.particle_loops; the same bits), as the caller knows how many threads it set.
    """
    nt = x.shape[0]
    rows = refresh_verlet_rows(x, k_.n_fluid, 2.0 * k_.h, SKIN * k_.h, rows, threaded)
    if pairs.nbr.shape[0] < rows.cand.shape[0]:
        pairs = new_pair_rows(nt, rows.cand.shape[0])
    vol = scratch[0]
    pr2 = scratch[1]
    tr2 = scratch[2:5].T  # (N, 3): xx, xy, yy of particle i at tr2[i]
    dmin = scratch[5]
    vol_new = scratch[6]
    if threaded:
        walls_and_volumes(k_.n_fluid, k_.rho0, k_.c, rho, p, mass, vol)
    else:
        walls_and_volumes_serial(k_.n_fluid, k_.rho0, k_.c, rho, p, mass, vol)
    nbr, cnt, w, f = pairs
    start = rows.start
    width = row_width(rows)
    summation_density(x, rows.cand, rows.ncand, start, width, k_.h, k_.n_fluid, mass, vol, k_.c,
                      rho, p, vol_new, dmin, nbr, cnt, w, f)
    strain_rate(x, nbr, cnt, start, width, f, vol_new, v, k_.eta, rho, p, eps, pr2, tr2)
    fluid_rates(k_, x, v, rho, pr2, tr2, eps, mass, nbr, cnt, start, w, f, a, av, de)
    nearest = minimum_of(dmin, k_.n_fluid) if threaded else minimum_of_serial(dmin, k_.n_fluid)
    return rows, pairs, nearest
