"""Kick-drift-kick around the `tvf` scheme's evaluation (tvf_equations.evaluate; its five
stages are set out in schemes/tvf.py), compiled with it.

Its per-particle loops run in parallel, each thread on the particles it takes in the passes,
or as their serial twins on one thread (solver.particle_loops says why); the failing particle
and the kinetic energy are read back serially, so both are those of a serial loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphcore.records import FAIL_NONE, FAIL_NONFINITE, H_IN_WALLS
from sphcore.schemes.tvf.equations import evaluate
from sphcore.solver.particle_loops import (
    copy_pair,
    first_failure,
    position_failure,
    record_history,
    serial_twin,
)


@njit(cache=True, parallel=True)
def kick_drift(x, u, ut, a, ab, half, dt, nf, lo, hi, x_keep, u_keep, ut_keep, codes):
    """Steps 1-3 for the fluid, in place: keep x, u, ut (restored if the step fails), kick
    u += half a, transport velocity ut = u + half ab [m/s], drift x += dt ut [m]; each
    particle's position_failure (outside [lo, hi]^2 or not finite) in codes."""
    for i in prange(nf):
        copy_pair(x, x_keep, i)
        copy_pair(u, u_keep, i)
        copy_pair(ut, ut_keep, i)
        u[i, 0] += half * a[i, 0]  # 1. kick
        u[i, 1] += half * a[i, 1]
        ut[i, 0] = u[i, 0] + half * ab[i, 0]  # 2. transport velocity
        ut[i, 1] = u[i, 1] + half * ab[i, 1]
        x[i, 0] += dt * ut[i, 0]  # 3. drift
        x[i, 1] += dt * ut[i, 1]
        codes[i] = position_failure(x[i, 0], x[i, 1], lo, hi)


@njit(cache=True, parallel=True)
def kick(x, u, a, rho, mass, half, nf, length, codes, ke_terms):
    """Step 5 for the fluid, in place: u += half a [m/s]; FAIL_NONFINITE in codes where u is
    not finite, and 0.5 m |u|^2 in ke_terms [J/m]. Returns the history's largest speed [m/s],
    least and largest density [kg/m^3] and the fluid particles inside the walls' layers
    (outside [0, length]^2); meaningless if a code is set."""
    vmax = 0.0
    rmin = math.inf
    rmax = -math.inf
    inside_walls = 0
    for i in prange(nf):
        u[i, 0] += half * a[i, 0]
        u[i, 1] += half * a[i, 1]
        finite = math.isfinite(u[i, 0]) and math.isfinite(u[i, 1])
        codes[i] = FAIL_NONE if finite else FAIL_NONFINITE
        sp2 = u[i, 0] ** 2 + u[i, 1] ** 2
        ke_terms[i] = 0.5 * mass[i] * sp2
        vmax = max(vmax, math.sqrt(sp2))
        rmin = min(rmin, rho[i])
        rmax = max(rmax, rho[i])
        if x[i, 0] < 0.0 or x[i, 0] > length or x[i, 1] < 0.0 or x[i, 1] > length:
            inside_walls += 1
    return vmax, rmin, rmax, inside_walls


@njit(cache=True, parallel=True)
def restore(x, u, ut, nf, x_keep, u_keep, ut_keep):
    """The fluid's x, u, ut as kick_drift kept them (a failed step undone)."""
    for i in prange(nf):
        copy_pair(x_keep, x, i)
        copy_pair(u_keep, u, i)
        copy_pair(ut_keep, ut, i)


kick_drift_serial = serial_twin(kick_drift)
kick_serial = serial_twin(kick)
restore_serial = serial_twin(restore)


@njit(cache=True)
def advance(k_, x, u, ut, rho, p, mass, a, ab, first, nsteps, hist, rows, pairs, vol, dmin,
            u_ghost, stress, threaded):
    """Advance nsteps of kick-drift-kick in place (x, u, ut, rho, p; walls fixed); returns
    (steps done, fail code, failing particle, rows, pairs). ``first``: evaluate at the initial
    positions before step 1. Positions and velocities of a failing step are not kept.
    ``threaded``: Numba has more than one thread (the caller knows; read inside compiled code,
    the count would keep Numba from caching this function), else the loops' serial twins."""
    nf = k_.n_fluid
    dt = k_.dt
    half = 0.5 * dt
    lo = -k_.outer
    hi = k_.length + k_.outer
    if first:
        rows, pairs, _ = evaluate(k_, x, u, ut, u, rho, p, rows, pairs, vol, dmin, u_ghost,
                                  stress, a, ab, threaded)
    x_keep = np.empty((nf, 2))
    u_keep = np.empty((nf, 2))
    ut_keep = np.empty((nf, 2))
    codes = np.empty(nf, np.int8)  # read back serially: a byte each
    ke_terms = np.empty(nf)
    for s in range(nsteps):
        if threaded:
            kick_drift(x, u, ut, a, ab, half, dt, nf, lo, hi, x_keep, u_keep, ut_keep, codes)
        else:
            kick_drift_serial(x, u, ut, a, ab, half, dt, nf, lo, hi, x_keep, u_keep, ut_keep,
                              codes)
        d = math.inf
        code, bad = first_failure(codes)
        if code == FAIL_NONE:
            rows, pairs, d = evaluate(k_, x, u, ut, u, rho, p, rows, pairs, vol, dmin, u_ghost,
                                      stress, a, ab, threaded)  # 4.
            if threaded:  # 5.
                vmax, rmin, rmax, inside_walls = kick(x, u, a, rho, mass, half, nf,
                                                      k_.length, codes, ke_terms)
            else:
                vmax, rmin, rmax, inside_walls = kick_serial(x, u, a, rho, mass, half, nf,
                                                             k_.length, codes, ke_terms)
            code, bad = first_failure(codes)
        if code != FAIL_NONE:
            if threaded:
                restore(x, u, ut, nf, x_keep, u_keep, ut_keep)
            else:
                restore_serial(x, u, ut, nf, x_keep, u_keep, ut_keep)
            return s, code, bad, rows, pairs
        record_history(hist, s, ke_terms, vmax, rmin, rmax, d)
        hist[s, H_IN_WALLS] = inside_walls
    return nsteps, FAIL_NONE, -1, rows, pairs
