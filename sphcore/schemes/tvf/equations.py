"""The `tvf` scheme's equations (docs/schemes/tvf.md: transport-velocity SPH with generalised
walls, Adami, Hu & Adams 2012 and 2013) as Numba passes composed from one inline function
per equation.

Gather loops throughout (results independent of the thread count). One evaluation: Verlet rows
-> pass 1 over all particles (pairs with 0 < r < 3h and their quintic W, grad W stored once;
number density, volume, fluid rho and p) -> pass 2 over walls (Shepard pressure, inverse-EOS
density, ghost velocity) -> the artificial stress of each fluid particle -> pass 3 over fluid
(momentum and background-pressure accelerations). stepping.py is kick-drift-kick around
``evaluate`` (its five stages are set out in scheme.py).
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit, prange

from sphcore.solver.generalised_walls import fluid_shepard_means
from sphcore.solver.kernels import QUINTIC_SUPPORT, quintic_pair, quintic_sigma, quintic_w
from sphcore.solver.neighbours import new_pair_rows, refresh_verlet_rows, row_width
from sphcore.solver.particle_loops import minimum_of, minimum_of_serial
from sphcore.solver.row_blocks import (
    ROW_BLOCK,
    TWO_LOOP_SUMS,
    block_end,
    counted_distance,
    entry,
    kernel_row,
    n_blocks,
    nearest_or_inf,
    padded,
    row_scratch,
)

SKIN = 0.15  # Verlet skin in units of h

# The constants of one run (SI).
TVFConstants = namedtuple("TVFConstants", [
    "n_fluid", "h", "mass", "rho0", "nu", "c0", "p0", "pb", "viscous_eps", "length", "dt",
    "outer"])


# --- one function per equation (docs/schemes/tvf.md, section named in each docstring) -----

@njit(cache=True, inline="always")
def equation_of_state(c0: float, rho0: float, rho: float) -> float:
    """Equation of state: p = c0^2 (rho - rho0) [Pa]."""
    return c0 * c0 * (rho - rho0)


@njit(cache=True, inline="always")
def wall_density(rho0: float, p0: float, p_wall: float) -> float:
    """Walls: density from the inverse EOS, rho_w = rho0 (p_w/p0 + 1) [kg/m^3]."""
    return rho0 * (p_wall / p0 + 1.0)


@njit(cache=True, inline="always")
def ghost_velocity(prescribed: float, shepard: float) -> float:
    """Walls: no slip, u_w^ghost = 2 u_w^prescribed - u_w^ (one component) [m/s]."""
    return 2.0 * prescribed - shepard


@njit(cache=True, inline="always")
def pair_volume_factor(vi: float, vj: float, mass: float) -> float:
    """Accelerations of a fluid particle i: (V_i^2 + V_j^2)/m, common to every term
    [m^2/kg]."""
    return (vi * vi + vj * vj) / mass


@njit(cache=True, inline="always")
def pressure_and_viscosity_means(rho_i: float, rho_j: float, p_i: float, p_j: float,
                                 nu: float) -> tuple[float, float]:
    """Accelerations of a fluid particle i: the pressure mean p~_ij = (rho_j p_i + rho_i p_j) /
    (rho_i + rho_j) [Pa] and the viscosity eta_ij = 2 eta_i eta_j / (eta_i + eta_j) with
    eta = rho nu, i.e. 2 nu rho_i rho_j / (rho_i + rho_j) [Pa s] (one division serves both)."""
    inv = 1.0 / (rho_i + rho_j)
    return (rho_j * p_i + rho_i * p_j) * inv, 2.0 * nu * rho_i * rho_j * inv


@njit(cache=True, inline="always")
def viscous_factor(eta_ij: float, f_ij: float, r2: float, eps_h2: float) -> float:
    """Accelerations of a fluid particle i: viscosity eta_ij F_ij / (r^2 + 0.01 h^2) with
    F_ij = x_ij . grad_i W_ij; times (V_i^2 + V_j^2)/m (u_i - u_j) it is the term [1/s]."""
    return eta_ij * f_ij / (r2 + eps_h2)


@njit(cache=True, inline="always")
def artificial_stress(rho: float, ux: float, uy: float, utx: float, uty: float
                      ) -> tuple[float, float, float, float]:
    """Accelerations of a fluid particle i: artificial stress A = rho u (u~ - u)^T as
    (A_xx, A_xy, A_yx, A_yy) [Pa]."""
    dx = utx - ux
    dy = uty - uy
    return rho * ux * dx, rho * ux * dy, rho * uy * dx, rho * uy * dy


# --- the passes ------------------------------------------------------------------------

@njit(cache=True, parallel=True)
def density_pass(x, cand, ncand, start, width, h, n_fluid, mass, c0, rho0, vol, rho, p, dmin, nbr,
                 cnt, w, f):
    """Density and volume: V_i = 1 / sum_j W_ij over all particles (self included) [m^2]; fluid
    rho = m/V [kg/m^3] and p from the EOS. Filters the candidates (back to back from start; none
    longer than width) to the pairs 0 < r < 3h, in the candidates' slots, storing j and, for a
    fluid particle, F_ij (grad_i W_ij = F_ij x_ij), for a wall particle W_ij; dmin = nearest
    fluid neighbour of each fluid particle [m]. Blocked rows (solver.row_blocks): gather,
    vectorised kernel, then compaction and sums."""
    radius = QUINTIC_SUPPORT * h
    inv_h = 1.0 / h
    sigma = quintic_sigma(h)
    w0 = quintic_w(0.0, h)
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
            fluid = i < n_fluid
            # fluid rows keep F (the acceleration pass), wall rows W (the wall pass), so
            # that 12 bytes per pair go to memory and back; chosen once per row, not per pair
            dst = f if fluid else w
            vals = fs if fluid else ws
            kernel_row(x, cand, o, i, m, quintic_pair, radius, inv_h, sigma, dxs, dys, rs, ws,
                       fs)
            total = w0
            near = math.inf
            k = 0
            for c in range(m):
                j = cand[entry(o, c)]
                r = rs[c]
                wij = ws[c]
                total += wij
                # branch-free (& not the short-circuit `and`, which cost the pass): always write,
                # advance only for a pair; a penalty in the minimum, not a ternary (row_blocks)
                keep = (0.0 < r) & (r < radius)
                near = min(near, counted_distance(r, (j < n_fluid) & keep))
                q = entry(o, k)
                nbr[q] = j
                dst[q] = vals[c]
                k += keep
            cnt[i] = k
            vol[i] = 1.0 / total
            if fluid:
                rho[i] = mass / vol[i]
                p[i] = equation_of_state(c0, rho0, rho[i])
            dmin[i] = nearest_or_inf(near, radius)


@njit(cache=True, parallel=True)
def wall_pass(n_fluid, rho0, p0, u, u_wall, nbr, cnt, start, w, rho, p, u_ghost):
    """Generalised walls over fluid neighbours only: p_w = sum p_f W / sum W (0 without fluid
    neighbours), rho_w from the inverse EOS, u_ghost = 2 u_prescribed - sum u_f W / sum W."""
    nt = cnt.shape[0]
    for i in prange(n_fluid, nt):
        pw, ux, uy = fluid_shepard_means(i, n_fluid, p, u, nbr, cnt, start, w)
        p[i] = pw
        rho[i] = wall_density(rho0, p0, pw)
        u_ghost[i, 0] = ghost_velocity(u_wall[i, 0], ux)
        u_ghost[i, 1] = ghost_velocity(u_wall[i, 1], uy)


@njit(cache=True, parallel=True)
def stress_pass(n_fluid, rho, u, ut, stress):
    """Artificial stress A = rho u (u~ - u)^T of every fluid particle, (xx, xy, yx, yy)."""
    for i in prange(n_fluid):
        a = artificial_stress(rho[i], u[i, 0], u[i, 1], ut[i, 0], ut[i, 1])
        for c in range(4):
            stress[i, c] = a[c]


@njit(cache=True, inline="always")
def pair_factors(k_, eps_h2, vi, ri, pi, dx, dy, fk, vj, rj, pj
                 ) -> tuple[float, float, float, float, float]:
    """Accelerations of a fluid particle i: the divisions of pair (i, j), with x_ij = (dx, dy)
    [m], F_ij = fk and particle j's
    V, rho, p = vj, rj, pj: (w_x, w_y) = grad_i W [1/m^3], g = (V_i^2 + V_j^2)/m, g p~_ij and
    g eta_ij F_ij / (r^2 + 0.01 h^2), each as docs/schemes/tvf.md writes it
    (pressure_and_viscosity_means, viscous_factor)."""
    wx = fk * dx
    wy = fk * dy
    g = pair_volume_factor(vi, vj, k_.mass)
    pt, eta_ij = pressure_and_viscosity_means(ri, rj, pi, pj, k_.nu)
    gv = g * viscous_factor(eta_ij, dx * wx + dy * wy, dx * dx + dy * dy, eps_h2)
    return wx, wy, g, g * pt, gv


@njit(cache=True, inline="always")
def pair_terms(n_fluid, own, u, u_ghost, stress, j, wx, wy, g, gpt, gv
               ) -> tuple[float, float, float, float, float, float, float, float]:
    """Accelerations of a fluid particle i: pair (i, j) from its pair_factors and own =
    particle i's (u_x, u_y, A_xx, A_xy, A_yx, A_yy): pressure (x, y), background (x, y),
    viscosity or no slip (x, y) and artificial stress (x, y) terms. A wall j's stress term is
    +0.0, which leaves a sum as it was (a sum that starts at +0.0 is never -0.0)."""
    uxi, uyi, axx, axy, ayx, ayy = own
    fluid = j < n_fluid
    # no slip against a wall particle's ghost velocity; stress from fluid only
    hg = 0.5 * g
    return (gpt * wx, gpt * wy, g * wx, g * wy,
            gv * (uxi - (u[j, 0] if fluid else u_ghost[j, 0])),
            gv * (uyi - (u[j, 1] if fluid else u_ghost[j, 1])),
            hg * ((axx + stress[j, 0]) * wx + (axy + stress[j, 1]) * wy) if fluid else 0.0,
            hg * ((ayx + stress[j, 2]) * wx + (ayy + stress[j, 3]) * wy) if fluid else 0.0)


@njit(cache=True, parallel=True)
def acceleration_pass(k_, x, u, u_ghost, vol, rho, p, stress, nbr, cnt, start, width, f, a, ab):
    """Fluid accelerations [m/s^2]: a = pressure (all j) + viscosity (fluid j) + no slip (wall
    j, with u_ghost) + artificial stress (fluid j); ab = background pressure (all j);
    grad W = F x_ij. Each sum runs over the row in ascending j, each pair's terms in that
    order. Two forms with the same bits (solver.row_blocks): where gathers vectorise, the
    pair terms into contiguous scratch, then the sums; elsewhere the inputs of the three
    divisions gathered first, the divisions in a loop of their own (vectorised), then the
    rest of the terms summed as they are made."""
    n_fluid = k_.n_fluid
    eps_h2 = k_.viscous_eps * k_.h * k_.h
    for b in prange(n_blocks(n_fluid)):
        c0 = row_scratch(width)
        c1 = row_scratch(width)
        c2 = row_scratch(width)
        c3 = row_scratch(width)
        c4 = row_scratch(width)
        c5 = row_scratch(width)
        c6 = row_scratch(width)
        c7 = row_scratch(width)
        for i in range(b * ROW_BLOCK, block_end(b, n_fluid)):
            xi, yi, vi, ri, pi = x[i, 0], x[i, 1], vol[i], rho[i], p[i]
            own = (u[i, 0], u[i, 1], stress[i, 0], stress[i, 1], stress[i, 2], stress[i, 3])
            m = cnt[i]
            o = start[i]
            ax = ay = bx = by = 0.0
            if TWO_LOOP_SUMS:
                for k in range(m):
                    j = nbr[entry(o, k)]
                    wx, wy, g, gpt, gv = pair_factors(
                        k_, eps_h2, vi, ri, pi, xi - x[j, 0], yi - x[j, 1], f[entry(o, k)],
                        vol[j], rho[j], p[j])
                    c0[k], c1[k], c2[k], c3[k], c4[k], c5[k], c6[k], c7[k] = pair_terms(
                        n_fluid, own, u, u_ghost, stress, j, wx, wy, g, gpt, gv)
                for k in range(m):
                    ax -= c0[k]
                    ay -= c1[k]
                    bx -= c2[k]
                    by -= c3[k]
                    ax += c4[k]
                    ay += c5[k]
                    ax += c6[k]
                    ay += c7[k]
            else:
                # gather the divisions' inputs, then divide LANES pairs at a time (row_blocks)
                for k in range(m):
                    j = nbr[entry(o, k)]
                    c0[k] = xi - x[j, 0]
                    c1[k] = yi - x[j, 1]
                    c2[k] = vol[j]
                    c3[k] = rho[j]
                    c4[k] = p[j]
                for k in range(padded(m)):
                    c0[k], c1[k], c2[k], c3[k], c4[k] = pair_factors(
                        k_, eps_h2, vi, ri, pi, c0[k], c1[k], f[entry(o, k)], c2[k], c3[k],
                        c4[k])
                for k in range(m):
                    tpx, tpy, tbx, tby, tvx, tvy, tsx, tsy = pair_terms(
                        n_fluid, own, u, u_ghost, stress, nbr[entry(o, k)], c0[k], c1[k],
                        c2[k], c3[k], c4[k])
                    ax -= tpx
                    ay -= tpy
                    bx -= tbx
                    by -= tby
                    ax += tvx
                    ay += tvy
                    ax += tsx
                    ay += tsy
            a[i, 0] = ax
            a[i, 1] = ay
            ab[i, 0] = k_.pb * bx
            ab[i, 1] = k_.pb * by


@njit(cache=True)
def evaluate(k_, x, u, ut, u_wall, rho, p, rows, pairs, vol, dmin, u_ghost, stress, a, ab,
             threaded=True):
    """One evaluation at x with momentum velocity u and transport velocity ut: volumes, fluid
    rho and p, wall p/rho/ghost velocity, then a and ab. Returns (rows, pairs, min fluid-fluid
    distance [m]); either set of rows may have been enlarged. ``threaded``: the per-particle
    loops on Numba's threads, else their serial twins (solver.particle_loops; the same bits)."""
    nt = x.shape[0]
    rows = refresh_verlet_rows(x, k_.n_fluid, QUINTIC_SUPPORT * k_.h, SKIN * k_.h, rows,
                               threaded)
    if pairs.nbr.shape[0] < rows.cand.shape[0]:
        pairs = new_pair_rows(nt, rows.cand.shape[0])
    nbr, cnt, w, f = pairs
    start = rows.start
    width = row_width(rows)
    density_pass(x, rows.cand, rows.ncand, start, width, k_.h, k_.n_fluid, k_.mass, k_.c0,
                 k_.rho0, vol, rho, p, dmin, nbr, cnt, w, f)
    wall_pass(k_.n_fluid, k_.rho0, k_.p0, u, u_wall, nbr, cnt, start, w, rho, p, u_ghost)
    stress_pass(k_.n_fluid, rho, u, ut, stress)
    acceleration_pass(k_, x, u, u_ghost, vol, rho, p, stress, nbr, cnt, start, width, f, a, ab)
    if threaded:  # else the serial twin (solver.particle_loops)
        return rows, pairs, minimum_of(dmin, k_.n_fluid)
    return rows, pairs, minimum_of_serial(dmin, k_.n_fluid)
