"""The `tvf` scheme: kick-drift-kick with the transport velocity around tvf_equations.evaluate,
its stability limits, `auto` sound speed and time step, as the object the run loop calls.

Start: u = u~ = 0, evaluate a and a^b at the initial positions. Each step (TVF.md):
1. u <- u + dt/2 a;  2. u~ <- u + dt/2 a^b (a^b of the previous evaluation);  3. x <- x + dt u~;
4. evaluate at the new x (u of 1, u~ of 2 in the artificial stress);  5. u <- u + dt/2 a.
The reported velocity is u after step 5 (the momentum velocity).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..params import TVFParams
from ..records import (
    FAIL_LEFT,
    FAIL_NONE,
    FAIL_NONFINITE,
    H_DMIN,
    H_IN_WALLS,
    H_KE,
    H_RHO_MAX,
    H_RHO_MIN,
    H_VMAX,
)
from ..solver.kernels import QUINTIC_SUPPORT
from ..solver.neighbours import new_pair_rows, new_verlet_rows
from ..solver.particles import Particles
from .tvf_equations import TVFConstants, evaluate

NAME = "tvf"
PARAMS = TVFParams
HISTORY = ("time", "kinetic_energy", "max_speed", "rho_min", "rho_max", "min_distance",
           "fluid_in_walls")
SNAPSHOT_FIELDS = ("x", "v", "rho", "p", "transport_velocity")
WALLS = "lattice"  # four layers of dummy particles on the continued lattice (cavity.walls)
WALL_LAYERS = 4
KERNEL_SUPPORT = QUINTIC_SUPPORT


def _h(params: TVFParams, n: int) -> float:
    return params.h_factor * params.length / n


def timestep_limits(params: TVFParams, n: int) -> dict[str, float]:
    """Time-step limits [s]: acoustic 0.25 h/(c0 + U) and viscous 0.125 h^2/nu (TVF.md)."""
    h = _h(params, n)
    return {"acoustic": 0.25 * h / (params.c0(n) + params.lid_speed),
            "viscous": 0.125 * h * h / params.nu}


def resolved_dt(params: TVFParams, n: int) -> float:
    """The time step [s]: the set dt, or the smallest stability limit (`auto`)."""
    if params.dt is not None:
        return float(params.dt)
    return min(timestep_limits(params, n).values())


def resolved_steps(params: TVFParams, n: int) -> int:
    """Steps of a run: the set steps, or ceil(t_end / dt)."""
    if params.steps is not None:
        return params.steps
    return max(1, math.ceil(params.t_end / resolved_dt(params, n) - 1e-9))


def constants(state: Particles, params: TVFParams) -> TVFConstants:
    """The compiled loop's constants at this resolution (scalars cast: one specialisation)."""
    n = round(math.sqrt(state.n_fluid))
    c0 = params.c0(n)
    return TVFConstants(
        int(state.n_fluid), float(state.h), float(state.mass[0]), float(params.rho0),
        float(params.nu), float(c0), float(params.rho0 * c0 * c0), float(params.p_background(n)),
        float(params.viscous_eps), float(params.length), float(resolved_dt(params, n)),
        float(WALL_LAYERS * state.spacing))


# The two checks that stop at the first bad particle are functions of their own: written as
# loops with a `break` inside advance, whose rows and pairs (nine arrays) stay live across
# them, Numba increfed and decrefed those arrays on every particle of the loop; that cost
# 14 % of a tvf step at 80^2 (measured).
@njit(cache=True)
def check_positions(x, nf, lo, hi) -> tuple[int, int]:
    """(fail code, first bad fluid particle) for non-finite positions or positions outside
    [lo, hi]^2 [m]; (FAIL_NONE, -1) when all are good."""
    for i in range(nf):
        if not (math.isfinite(x[i, 0]) and math.isfinite(x[i, 1])):
            return FAIL_NONFINITE, i
        if x[i, 0] < lo or x[i, 0] > hi or x[i, 1] < lo or x[i, 1] > hi:
            return FAIL_LEFT, i
    return FAIL_NONE, -1


@njit(cache=True)
def kick_and_check(u, a, half, nf) -> tuple[int, int]:
    """u <- u + half a for the fluid (half = dt/2 [s]), stopping at the first non-finite
    velocity: (fail code, particle), (FAIL_NONE, -1) when all are finite."""
    for i in range(nf):
        u[i, 0] += half * a[i, 0]
        u[i, 1] += half * a[i, 1]
        if not (math.isfinite(u[i, 0]) and math.isfinite(u[i, 1])):
            return FAIL_NONFINITE, i
    return FAIL_NONE, -1


@njit(cache=True)
def advance(k_, x, u, ut, rho, p, mass, a, ab, first, nsteps, hist, rows, pairs, vol, dmin,
            u_ghost, stress):
    """Advance nsteps of kick-drift-kick in place (x, u, ut, rho, p; walls fixed); returns
    (steps done, fail code, failing particle, rows, pairs). ``first``: evaluate at the initial
    positions before step 1. Positions and velocities of a failing step are not kept."""
    nf = k_.n_fluid
    dt = k_.dt
    half = 0.5 * dt
    lo = -k_.outer
    hi = k_.length + k_.outer
    if first:
        rows, pairs, _ = evaluate(k_, x, u, ut, u, rho, p, rows, pairs, vol, dmin, u_ghost,
                                  stress, a, ab)
    x_keep = x[:nf].copy()
    u_keep = u[:nf].copy()
    ut_keep = ut[:nf].copy()
    for s in range(nsteps):
        for i in range(nf):
            # the state before the step, kept in the loop that overwrites it (1 % of a step
            # against separate slice copies)
            x_keep[i, 0] = x[i, 0]
            x_keep[i, 1] = x[i, 1]
            u_keep[i, 0] = u[i, 0]
            u_keep[i, 1] = u[i, 1]
            ut_keep[i, 0] = ut[i, 0]
            ut_keep[i, 1] = ut[i, 1]
            u[i, 0] += half * a[i, 0]  # 1. kick
            u[i, 1] += half * a[i, 1]
            ut[i, 0] = u[i, 0] + half * ab[i, 0]  # 2. transport velocity
            ut[i, 1] = u[i, 1] + half * ab[i, 1]
            x[i, 0] += dt * ut[i, 0]  # 3. drift
            x[i, 1] += dt * ut[i, 1]
        d = math.inf
        code, bad = check_positions(x, nf, lo, hi)
        if code == FAIL_NONE:
            rows, pairs, d = evaluate(k_, x, u, ut, u, rho, p, rows, pairs, vol, dmin, u_ghost,
                                      stress, a, ab)  # 4.
            code, bad = kick_and_check(u, a, half, nf)  # 5.
        if code != FAIL_NONE:
            x[:nf] = x_keep
            u[:nf] = u_keep
            ut[:nf] = ut_keep
            return s, code, bad, rows, pairs
        ke = 0.0
        vmax = 0.0
        rmin = math.inf
        rmax = -math.inf
        inside_walls = 0
        for i in range(nf):
            sp2 = u[i, 0] ** 2 + u[i, 1] ** 2
            ke += 0.5 * mass[i] * sp2
            vmax = max(vmax, math.sqrt(sp2))
            rmin = min(rmin, rho[i])
            rmax = max(rmax, rho[i])
            if x[i, 0] < 0.0 or x[i, 0] > k_.length or x[i, 1] < 0.0 or x[i, 1] > k_.length:
                inside_walls += 1
        hist[s, H_KE] = ke
        hist[s, H_VMAX] = vmax
        hist[s, H_RHO_MIN] = rmin
        hist[s, H_RHO_MAX] = rmax
        hist[s, H_DMIN] = d
        hist[s, H_IN_WALLS] = inside_walls
    return nsteps, FAIL_NONE, -1, rows, pairs


class Stepper:
    """The state of one `tvf` run between chunks of steps (particles in the loop's order)."""

    def __init__(self, state: Particles, params: TVFParams) -> None:
        n = state.n_total
        self.state = state
        self.k = constants(state, params)
        self.ut = state.v.copy()  # u~ = u = 0 for the fluid; walls keep their velocity
        self.a = np.zeros((n, 2))
        self.ab = np.zeros((n, 2))
        self.rows = new_verlet_rows(n, 64)
        self.pairs = new_pair_rows(n, 0)  # sized at the first evaluation
        self.vol = np.zeros(n)
        self.dmin = np.zeros(n)
        self.u_ghost = np.zeros((n, 2))
        self.stress = np.zeros((n, 4))

    def advance(self, first: bool, nsteps: int, hist: np.ndarray) -> tuple[int, int, int]:
        """Run nsteps (evaluating the start first when ``first``); (done, fail code, particle)."""
        s = self.state
        done, code, bad, self.rows, self.pairs = advance(
            self.k, s.x, s.v, self.ut, s.rho, s.p, s.mass, self.a, self.ab, bool(first),
            int(nsteps), hist, self.rows, self.pairs, self.vol, self.dmin, self.u_ghost,
            self.stress)
        return done, code, bad

    def snapshot_extra(self) -> dict[str, np.ndarray]:
        """The transport velocity u~ [m/s] beside x, v (= u), rho, p."""
        return {"transport_velocity": self.ut}
