"""DualSPHysics's symplectic step around the `delta` scheme's evaluation (equations.evaluate),
compiled with it (docs/schemes/delta.md, "Time stepping").

Step n starts from (x^n, u^n, rho^n) with a^n, D rho^n of the evaluation there (the previous
step's last, or the start's): half step, evaluation at (x^1/2, u^1/2, rho^1/2), the full
update, then the evaluation at (x^{n+1}, u^{n+1}, rho^{n+1}) that the next step starts from.
Two evaluations per step. Its per-particle loops run in parallel, or as their serial twins on
one thread (solver.particle_loops); the failing particle and the kinetic energy are read back
serially, so both are those of a serial loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphcore.records import FAIL_NONE, H_IN_WALLS
from sphcore.schemes.delta.equations import density_update, equation_of_state, evaluate
from sphcore.solver.particle_loops import (
    copy_pair,
    first_failure,
    position_failure,
    record_history,
    serial_twin,
    step_failure,
)


@njit(cache=True, parallel=True)
def half_step(x, u, rho, a, drho, half, nf, lo, hi, x_keep, u_keep, rho_keep, codes):
    """Step 2 for the fluid, in place: keep x^n, u^n, rho^n, then x^1/2 = x^n + dt/2 u^n [m],
    u^1/2 = u^n + dt/2 a^n [m/s], rho^1/2 = rho^n + dt/2 D rho^n [kg/m^3]; each particle's
    position_failure (outside [lo, hi]^2 or not finite) in codes."""
    for i in prange(nf):
        copy_pair(x, x_keep, i)
        copy_pair(u, u_keep, i)
        rho_keep[i] = rho[i]
        x[i, 0] += half * u[i, 0]
        x[i, 1] += half * u[i, 1]
        u[i, 0] += half * a[i, 0]
        u[i, 1] += half * a[i, 1]
        rho[i] += half * drho[i]
        codes[i] = position_failure(x[i, 0], x[i, 1], lo, hi)


@njit(cache=True, parallel=True)
def full_step(x, u, rho, a, drho, mass, dt, nf, lo, hi, length, x_keep, u_keep, rho_keep,
              codes, ke_terms):
    """Step 4 for the fluid, in place, from the kept x^n, u^n, rho^n and the half step's
    a^1/2, D rho^1/2 (rho holds rho^1/2): u^{n+1} = u^n + dt a^1/2, x^{n+1} = x^n + dt
    (u^{n+1} + u^n)/2, rho^{n+1} = rho^n (2 - eps)/(2 + eps); step_failure in codes and
    0.5 m |u|^2 in ke_terms [J/m]. Returns the largest speed [m/s], least and largest density
    [kg/m^3] and the fluid particles inside the walls' layers (outside [0, length]^2)."""
    vmax = 0.0
    rmin = math.inf
    rmax = -math.inf
    inside_walls = 0
    for i in prange(nf):
        u[i, 0] = u_keep[i, 0] + dt * a[i, 0]
        u[i, 1] = u_keep[i, 1] + dt * a[i, 1]
        x[i, 0] = x_keep[i, 0] + dt * (u[i, 0] + u_keep[i, 0]) * 0.5
        x[i, 1] = x_keep[i, 1] + dt * (u[i, 1] + u_keep[i, 1]) * 0.5
        rho[i] = density_update(rho_keep[i], drho[i], rho[i], dt)
        codes[i] = step_failure(x[i, 0], x[i, 1], u[i, 0], u[i, 1], lo, hi)
        sp2 = u[i, 0] ** 2 + u[i, 1] ** 2
        ke_terms[i] = 0.5 * mass[i] * sp2
        vmax = max(vmax, math.sqrt(sp2))
        rmin = min(rmin, rho[i])
        rmax = max(rmax, rho[i])
        if x[i, 0] < 0.0 or x[i, 0] > length or x[i, 1] < 0.0 or x[i, 1] > length:
            inside_walls += 1
    return vmax, rmin, rmax, inside_walls


@njit(cache=True, parallel=True)
def restore(x, u, rho, p, nf, c0, rho0, x_keep, u_keep, rho_keep):
    """The fluid's x, u, rho as half_step kept them, and p from that rho (a failed step
    undone)."""
    for i in prange(nf):
        copy_pair(x_keep, x, i)
        copy_pair(u_keep, u, i)
        rho[i] = rho_keep[i]
        p[i] = equation_of_state(c0, rho0, rho[i])


half_step_serial = serial_twin(half_step)
full_step_serial = serial_twin(full_step)
restore_serial = serial_twin(restore)


@njit(cache=True)
def advance(k_, x, u, rho, p, mass, a, drho, first, nsteps, hist, rows, pairs, dmin, u_ghost,
            threaded):
    """Advance nsteps symplectic steps in place (x, u, rho, p; walls fixed); returns (steps
    done, fail code, failing particle, rows, pairs). ``first``: evaluate at the initial state
    before step 1. A failing step is undone. ``threaded``: Numba has more than one thread
    (read inside compiled code, the count would keep Numba from caching this function)."""
    nf = k_.n_fluid
    dt = k_.dt
    half = 0.5 * dt
    lo = -k_.outer
    hi = k_.length + k_.outer
    if first:
        rows, pairs, _ = evaluate(k_, x, u, rho, p, rows, pairs, dmin, u_ghost, a, drho,
                                  threaded)
    x_keep = np.empty((nf, 2))
    u_keep = np.empty((nf, 2))
    rho_keep = np.empty(nf)
    codes = np.empty(nf, np.int8)  # read back serially: a byte each
    ke_terms = np.empty(nf)
    for s in range(nsteps):
        if threaded:
            half_step(x, u, rho, a, drho, half, nf, lo, hi, x_keep, u_keep, rho_keep, codes)
        else:
            half_step_serial(x, u, rho, a, drho, half, nf, lo, hi, x_keep, u_keep, rho_keep,
                             codes)
        d = math.inf
        code, bad = first_failure(codes)
        if code == FAIL_NONE:
            rows, pairs, _ = evaluate(k_, x, u, rho, p, rows, pairs, dmin, u_ghost, a, drho,
                                      threaded)  # 3.
            if threaded:  # 4.
                vmax, rmin, rmax, inside_walls = full_step(
                    x, u, rho, a, drho, mass, dt, nf, lo, hi, k_.length, x_keep, u_keep,
                    rho_keep, codes, ke_terms)
            else:
                vmax, rmin, rmax, inside_walls = full_step_serial(
                    x, u, rho, a, drho, mass, dt, nf, lo, hi, k_.length, x_keep, u_keep,
                    rho_keep, codes, ke_terms)
            code, bad = first_failure(codes)
            if code == FAIL_NONE:  # 1. of the next step: the rates at the new state
                rows, pairs, d = evaluate(k_, x, u, rho, p, rows, pairs, dmin, u_ghost, a,
                                          drho, threaded)
        if code != FAIL_NONE:
            if threaded:
                restore(x, u, rho, p, nf, k_.c0, k_.rho0, x_keep, u_keep, rho_keep)
            else:
                restore_serial(x, u, rho, p, nf, k_.c0, k_.rho0, x_keep, u_keep, rho_keep)
            return s, code, bad, rows, pairs
        record_history(hist, s, ke_terms, vmax, rmin, rmax, d)
        hist[s, H_IN_WALLS] = inside_walls
    return nsteps, FAIL_NONE, -1, rows, pairs
