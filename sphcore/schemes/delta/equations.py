"""The `delta` scheme's equations (docs/schemes/delta.md: δ-SPH with density diffusion, a
Wendland C2 kernel, laminar viscosity and generalised walls) as Numba passes composed from one
inline function per equation.

Gather loops throughout (results independent of the thread count). One evaluation at
(x, u, rho): Verlet rows -> pass 1 over all particles (pairs with 0 < r < 2h and their
Wendland W or grad W stored once; fluid p from the equation of state) -> pass 2 over walls
(Shepard pressure, density, ghost velocity) -> pass 3 over fluid (D rho and a). The
symplectic step around ``evaluate`` is in stepping.py.
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit, prange

from sphcore.solver.generalised_walls import fluid_shepard_means
from sphcore.solver.kernels import WENDLAND_SUPPORT, wendland_pair, wendland_sigma
from sphcore.solver.neighbours import new_pair_rows, refresh_verlet_rows, row_width
from sphcore.solver.particle_loops import minimum_of, minimum_of_serial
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

SKIN = 0.1  # Verlet skin in units of h (0.15 of the spacing, as tvf's)

# The constants of one run (SI).
DeltaConstants = namedtuple("DeltaConstants", [
    "n_fluid", "h", "mass", "rho0", "nu", "c0", "delta", "viscous_eps", "length", "dt",
    "outer"])


# --- one function per equation (docs/schemes/delta.md, section named in each docstring) ----

@njit(cache=True, inline="always")
def equation_of_state(c0: float, rho0: float, rho: float) -> float:
    """Equation of state: p = c0^2 (rho - rho0) [Pa]."""
    return c0 * c0 * (rho - rho0)


@njit(cache=True, inline="always")
def wall_density(rho0: float, c0: float, p_wall: float) -> float:
    """Walls: rho_w = rho0 + p_w / c0^2 [kg/m^3]."""
    return rho0 + p_wall / (c0 * c0)


@njit(cache=True, inline="always")
def ghost_velocity(prescribed: float, shepard: float) -> float:
    """Walls: u_w^g = 2 u_w - sum_f u_f W_wf / sum_f W_wf (one component) [m/s]."""
    return 2.0 * prescribed - shepard


@njit(cache=True, inline="always")
def continuity(mass: float, uijx: float, uijy: float, wx: float, wy: float) -> float:
    """Rates, Continuity: m u_ij . grad_i W_ij [kg/(m^2 s)] (a wall j with its prescribed
    velocity)."""
    return mass * (uijx * wx + uijy * wy)


@njit(cache=True, inline="always")
def density_diffusion(delta_h_c0: float, mass: float, rho_i: float, rho_j: float, f_ij: float,
                      r2: float) -> float:
    """Rates, Density diffusion: delta h c0 (m/rho_j) 2 (rho_i - rho_j) F_ij / r^2 with
    F_ij = x_ij . grad_i W_ij (fluid j only) [kg/(m^2 s)]."""
    return delta_h_c0 * (mass / rho_j) * 2.0 * (rho_i - rho_j) * f_ij / r2


@njit(cache=True, inline="always")
def pressure_factor(mass: float, p_i: float, p_j: float, rho_i: float, rho_j: float) -> float:
    """Rates, Pressure: m (p_i + p_j) / (rho_i rho_j); a_i -= this times grad_i W_ij, an
    acceleration [m/s^2]."""
    return mass * (p_i + p_j) / (rho_i * rho_j)


@njit(cache=True, inline="always")
def viscous_factor(mass: float, nu: float, f_ij: float, rho_i: float, rho_j: float, r2: float,
                   eps_h2: float) -> float:
    """Rates, Laminar viscosity: m 4 nu F_ij / ((rho_i + rho_j)(r^2 + 0.01 h^2)); times
    u_ij (u_i - u_j^g for a wall j) it is the term [m/s^2]."""
    return mass * 4.0 * nu * f_ij / ((rho_i + rho_j) * (r2 + eps_h2))


@njit(cache=True, inline="always")
def density_update(rho_n: float, drho_half: float, rho_half: float, dt: float) -> float:
    """Time stepping, step 4: rho^{n+1} = rho^n (2 - eps)/(2 + eps), eps = -(D rho^1/2 /
    rho^1/2) dt [kg/m^3]."""
    eps = -(drho_half / rho_half) * dt
    return rho_n * (2.0 - eps) / (2.0 + eps)


# --- the passes ------------------------------------------------------------------------

@njit(cache=True, parallel=True)
def pair_pass(x, cand, ncand, start, width, h, n_fluid, c0, rho0, rho, p, dmin, nbr, cnt, w,
              f):
    """Filters the candidates (back to back from start; none longer than width) to the pairs
    0 < r < 2h, in the candidates' slots, storing j and, for a fluid particle, F with
    grad_i W_ij = F x_ij, for a wall particle W_ij; fluid p from the equation of state; dmin =
    nearest fluid neighbour of each fluid particle [m]. Blocked rows (solver.row_blocks)."""
    radius = WENDLAND_SUPPORT * h
    inv_h = 1.0 / h
    sigma = wendland_sigma(h)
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
            dst = f if fluid else w  # fluid rows keep grad W (rates), wall rows W (walls)
            vals = fs if fluid else ws
            kernel_row(x, cand, o, i, m, wendland_pair, radius, inv_h, sigma, dxs, dys, rs, ws,
                       fs)
            near = math.inf
            k = 0
            for c in range(m):
                j = cand[entry(o, c)]
                r = rs[c]
                keep = (0.0 < r) & (r < radius)
                near = min(near, counted_distance(r, (j < n_fluid) & keep))
                q = entry(o, k)
                nbr[q] = j
                dst[q] = vals[c]
                k += keep
            cnt[i] = k
            if fluid:
                p[i] = equation_of_state(c0, rho0, rho[i])
            dmin[i] = nearest_or_inf(near, radius)


@njit(cache=True, parallel=True)
def wall_pass(n_fluid, rho0, c0, u, nbr, cnt, start, w, rho, p, u_ghost):
    """Walls over fluid neighbours only: p_w = sum p_f W / sum W (0 without fluid
    neighbours), rho_w = rho0 + p_w/c0^2, u_ghost = 2 u_w - sum u_f W / sum W (2 u_w without
    fluid neighbours); u holds each wall particle's prescribed velocity."""
    nt = cnt.shape[0]
    for i in prange(n_fluid, nt):
        pw, ux, uy = fluid_shepard_means(i, n_fluid, p, u, nbr, cnt, start, w)
        p[i] = pw
        rho[i] = wall_density(rho0, c0, pw)
        u_ghost[i, 0] = ghost_velocity(u[i, 0], ux)
        u_ghost[i, 1] = ghost_velocity(u[i, 1], uy)


@njit(cache=True, parallel=True)
def rates_pass(k_, x, u, u_ghost, rho, p, nbr, cnt, start, f, a, drho):
    """Fluid rates: D rho = continuity (all j, a wall j with its prescribed velocity) + density
    diffusion (fluid j) [kg/(m^2 s)]; a = pressure (all j) + laminar viscosity (fluid j with
    u_j, wall j with its ghost velocity) [m/s^2]. Each sum runs over the row in ascending j,
    each pair's terms in the order of docs/schemes/delta.md, "Rates"."""
    n_fluid = k_.n_fluid
    mass = k_.mass
    eps_h2 = k_.viscous_eps * k_.h * k_.h
    delta_h_c0 = k_.delta * k_.h * k_.c0
    for b in prange(n_blocks(n_fluid)):
        for i in range(b * ROW_BLOCK, block_end(b, n_fluid)):
            xi, yi, ri, pi = x[i, 0], x[i, 1], rho[i], p[i]
            uxi, uyi = u[i, 0], u[i, 1]
            o = start[i]
            dr = 0.0
            ax = 0.0
            ay = 0.0
            for k in range(cnt[i]):
                q = entry(o, k)
                j = nbr[q]
                dx = xi - x[j, 0]
                dy = yi - x[j, 1]
                wx = f[q] * dx
                wy = f[q] * dy
                r2 = dx * dx + dy * dy
                fij = dx * wx + dy * wy
                rj = rho[j]
                dr += continuity(mass, uxi - u[j, 0], uyi - u[j, 1], wx, wy)
                pf = pressure_factor(mass, pi, p[j], ri, rj)
                ax -= pf * wx
                ay -= pf * wy
                vf = viscous_factor(mass, k_.nu, fij, ri, rj, r2, eps_h2)
                if j < n_fluid:
                    dr += density_diffusion(delta_h_c0, mass, ri, rj, fij, r2)
                    ax += vf * (uxi - u[j, 0])
                    ay += vf * (uyi - u[j, 1])
                else:
                    ax += vf * (uxi - u_ghost[j, 0])
                    ay += vf * (uyi - u_ghost[j, 1])
            drho[i] = dr
            a[i, 0] = ax
            a[i, 1] = ay


@njit(cache=True)
def evaluate(k_, x, u, rho, p, rows, pairs, dmin, u_ghost, a, drho, threaded=True):
    """One evaluation at (x, u, rho): fluid p, wall p/rho/ghost velocity, then D rho and a of
    the fluid. Returns (rows, pairs, min fluid-fluid distance [m]); either set of rows may have
    been enlarged. ``threaded``: the per-particle loops on Numba's threads, else their serial
    twins (solver.particle_loops; the same bits)."""
    nt = x.shape[0]
    rows = refresh_verlet_rows(x, k_.n_fluid, WENDLAND_SUPPORT * k_.h, SKIN * k_.h, rows,
                               threaded)
    if pairs.nbr.shape[0] < rows.cand.shape[0]:
        pairs = new_pair_rows(nt, rows.cand.shape[0])
    nbr, cnt, w, f = pairs
    start = rows.start
    width = row_width(rows)
    pair_pass(x, rows.cand, rows.ncand, start, width, k_.h, k_.n_fluid, k_.c0, k_.rho0, rho, p,
              dmin, nbr, cnt, w, f)
    wall_pass(k_.n_fluid, k_.rho0, k_.c0, u, nbr, cnt, start, w, rho, p, u_ghost)
    rates_pass(k_, x, u, u_ghost, rho, p, nbr, cnt, start, f, a, drho)
    if threaded:
        return rows, pairs, minimum_of(dmin, k_.n_fluid)
    return rows, pairs, minimum_of_serial(dmin, k_.n_fluid)
