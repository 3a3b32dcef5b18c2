"""The book's leapfrog around the paper scheme's evaluation (paper_equations.evaluate; the
time levels are set out in schemes/paper.py), compiled with it.

Its per-particle loops run in parallel, each thread on the particles it takes in the passes,
or as their serial twins on one thread (solver.particle_loops says why); the failing particle
and the kinetic energy are read back serially, so both are those of a serial loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from sphcore.records import FAIL_NONE
from sphcore.schemes.paper.equations import evaluate
from sphcore.solver.particle_loops import (
    copy_pair,
    first_failure,
    record_history,
    serial_twin,
    step_failure,
)


@njit(cache=True, inline="always")
def copy_state(i, n_fluid, x, v, e, rho, p, to_x, to_v, to_e, to_rho, to_p) -> None:
    """Particle i's rho and p, and for a fluid particle x, v and e, into the to_ arrays: the
    state kept before a step, and put back when it fails."""
    to_rho[i] = rho[i]
    to_p[i] = p[i]
    if i < n_fluid:
        copy_pair(x, to_x, i)
        copy_pair(v, to_v, i)
        to_e[i] = e[i]


@njit(cache=True, parallel=True)
def keep_and_predict(x, v, e, rho, p, a, half, n_fluid, keep_x, keep_v, keep_e, keep_rho,
                     keep_p, vv):
    """The state before the step (restored if it fails) and the predicted velocities
    vv = v + half a of the fluid, v of the walls [m/s] (half = 0 at the first step)."""
    for i in prange(rho.shape[0]):
        copy_state(i, n_fluid, x, v, e, rho, p, keep_x, keep_v, keep_e, keep_rho, keep_p)
        if i < n_fluid:
            vv[i, 0] = v[i, 0] + half * a[i, 0]
            vv[i, 1] = v[i, 1] + half * a[i, 1]
        else:
            copy_pair(v, vv, i)


@njit(cache=True, parallel=True)
def kick_drift(x, v, e, a, av, de, mass, rho, kick, dt, n_fluid, length, codes, ke_terms):
    """The fluid's new velocities v + kick a + av [m/s], positions x + dt v [m] and energies
    e + kick de [J/kg], in place; each particle's step_failure in codes and 0.5 m |v|^2 in
    ke_terms [J/m]. Returns the largest speed [m/s] and the least and largest density
    [kg/m^3] (the history; meaningless if a code is set)."""
    vmax = 0.0
    rmin = math.inf
    rmax = -math.inf
    for i in prange(n_fluid):
        vx = v[i, 0] + kick * a[i, 0] + av[i, 0]
        vy = v[i, 1] + kick * a[i, 1] + av[i, 1]
        px = x[i, 0] + dt * vx
        py = x[i, 1] + dt * vy
        codes[i] = step_failure(px, py, vx, vy, 0.0, length)
        v[i, 0] = vx
        v[i, 1] = vy
        x[i, 0] = px
        x[i, 1] = py
        e[i] += kick * de[i]
        sp2 = vx**2 + vy**2
        ke_terms[i] = 0.5 * mass[i] * sp2
        vmax = max(vmax, math.sqrt(sp2))
        rmin = min(rmin, rho[i])
        rmax = max(rmax, rho[i])
    return vmax, rmin, rmax


@njit(cache=True, parallel=True)
def restore(x, v, e, rho, p, n_fluid, keep_x, keep_v, keep_e, keep_rho, keep_p):
    """The state keep_and_predict kept, back in place (a failed step undone)."""
    for i in prange(rho.shape[0]):
        copy_state(i, n_fluid, keep_x, keep_v, keep_e, keep_rho, keep_p, x, v, e, rho, p)


keep_and_predict_serial = serial_twin(keep_and_predict)
kick_drift_serial = serial_twin(kick_drift)
restore_serial = serial_twin(restore)


@njit(cache=True)
def advance(k_, x, v, rho, p, e, mass, a, av, de, eps, first, nsteps, hist, rows, pairs,
            scratch, threaded):
    """Advance nsteps of the book's leapfrog in place; returns (steps done, fail code,
    failing particle, Verlet rows, pair rows). hist rows get the H_* columns of each step.
    A failing step is undone: the state is the one after the last good step. ``threaded``:
    Numba has more than one thread (the caller knows; read inside compiled code, the count
    would keep Numba from caching this function), else the loops' serial twins."""
    nt = x.shape[0]
    n_fluid = k_.n_fluid
    dt = k_.dt
    vv = np.empty((nt, 2))
    keep_x = np.empty((n_fluid, 2))
    keep_v = np.empty((n_fluid, 2))
    keep_e = np.empty(n_fluid)
    keep_rho = np.empty(nt)
    keep_p = np.empty(nt)
    codes = np.empty(n_fluid, np.int8)  # read back serially: a byte each
    ke_terms = np.empty(n_fluid)
    for s in range(nsteps):
        is_first = first and s == 0
        # v_pred = v^{k-1/2} + dt/2 a^{k-1} (v^0 itself at the first step)
        half = 0.0 if is_first else 0.5 * dt
        if threaded:
            keep_and_predict(x, v, e, rho, p, a, half, n_fluid, keep_x, keep_v, keep_e,
                             keep_rho, keep_p, vv)
        else:
            keep_and_predict_serial(x, v, e, rho, p, a, half, n_fluid, keep_x, keep_v, keep_e,
                                    keep_rho, keep_p, vv)
        rows, pairs, dmin = evaluate(k_, x, vv, rho, p, mass, rows, pairs, scratch, a, av, de,
                                     eps, threaded)
        kick = 0.5 * dt if is_first else dt
        if threaded:
            vmax, rmin, rmax = kick_drift(x, v, e, a, av, de, mass, rho, kick, dt, n_fluid,
                                          k_.length, codes, ke_terms)
        else:
            vmax, rmin, rmax = kick_drift_serial(x, v, e, a, av, de, mass, rho, kick, dt,
                                                 n_fluid, k_.length, codes, ke_terms)
        code, bad = first_failure(codes)
        if code != FAIL_NONE:
            if threaded:
                restore(x, v, e, rho, p, n_fluid, keep_x, keep_v, keep_e, keep_rho, keep_p)
            else:
                restore_serial(x, v, e, rho, p, n_fluid, keep_x, keep_v, keep_e, keep_rho,
                               keep_p)
            return s, code, bad, rows, pairs
        record_history(hist, s, ke_terms, vmax, rmin, rmax, dmin)
    return nsteps, FAIL_NONE, -1, rows, pairs
