"""The `paper` scheme: the book's leapfrog around paper_equations.evaluate, its stability
limits and parameters, as the object the run loop calls (docs/formulation.md, "Time stepping").

Time level k holds x^k and the half-step velocity v^{k-1/2}. Step s = 1 evaluates at (x^0, v^0)
and sets v^{1/2} = v^0 + dt/2 a^0 + av^0; step s >= 2 (k = s - 1) evaluates at
(x^k, v^{k-1/2} + dt/2 a^{k-1}) and sets v^{k+1/2} = v^{k-1/2} + dt a^k + av^k. Both then move
x^{k+1} = x^k + dt v^{k+1/2}. XSPH's av is added once per step, not multiplied by dt.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..params import SchemeParams
from ..records import (
    FAIL_LEFT,
    FAIL_NONE,
    FAIL_NONFINITE,
    H_DMIN,
    H_KE,
    H_RHO_MAX,
    H_RHO_MIN,
    H_VMAX,
)
from ..solver.neighbours import new_pair_rows, new_verlet_rows
from ..solver.particles import Particles
from .paper_equations import PaperConstants, evaluate, new_scratch

NAME = "paper"
PARAMS = SchemeParams
HISTORY = ("time", "kinetic_energy", "max_speed", "rho_min", "rho_max", "min_distance")
SNAPSHOT_FIELDS = ("x", "v", "rho", "p")
WALLS = "lines"  # 8n particles on the wall lines at spacing d/2 (cavity.walls)
KERNEL_SUPPORT = 2.0  # in units of h


def timestep_limits(params: SchemeParams, n: int) -> dict[str, float]:
    """Time-step limits [s] for spacing L/n: viscous 0.125 h^2/nu, acoustic 0.25 h/c, and the
    wall force's 1/omega with omega^2 = (p1 - p2) D / r0^2 its stiffness at r = r0 (leapfrog is
    stable below 2/omega; one half of that leaves the margin the other two limits also keep)."""
    d = params.length / n
    h = params.h_factor * d
    r0 = params.wall_r0_factor * d
    stiffness = (params.wall_p1 - params.wall_p2) * params.wall_strength / r0**2
    wall = math.inf if stiffness <= 0 else 1.0 / math.sqrt(stiffness)
    return {
        "viscous": 0.125 * h * h / params.nu,
        "acoustic": 0.25 * h / params.sound_speed,
        "wall_force": wall,
    }


def resolved_dt(params: SchemeParams, n: int) -> float:
    """The time step of a run [s]: the paper's dt is always given."""
    return params.dt


def resolved_steps(params: SchemeParams, n: int) -> int:
    """Steps of a run: ceil(t_end/dt) when t_end is set, else params.steps."""
    return params.run_steps


def constants(state: Particles, params: SchemeParams) -> PaperConstants:
    """The compiled loop's constants; scalars cast so that one specialisation serves all."""
    return PaperConstants(
        int(state.n_fluid), float(state.h), float(params.rho0), float(params.sound_speed),
        float(params.eta), float(params.wall_r0_factor * state.spacing),
        float(params.wall_strength), int(params.wall_p1), int(params.wall_p2),
        float(params.xsph_eps), float(params.length), float(params.dt))


# A function of its own, not a loop with `break` inside advance: there Numba increfed and
# decrefed the rows, pairs and scratch arrays that stay live across it on every particle
# (as in the tvf scheme, where it cost 14 % of a step).
@njit(cache=True)
def kick_drift_check(x, v, a, av, kick, dt, n_fluid, length, xn, vn) -> tuple[int, int]:
    """New fluid velocities vn = v + kick a + av [m/s] and positions xn = x + dt vn [m],
    stopping at the first particle that is non-finite or outside [0, length]^2:
    (fail code, particle), (FAIL_NONE, -1) when all are good."""
    for i in range(n_fluid):
        vx = v[i, 0] + kick * a[i, 0] + av[i, 0]
        vy = v[i, 1] + kick * a[i, 1] + av[i, 1]
        px = x[i, 0] + dt * vx
        py = x[i, 1] + dt * vy
        if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(vx)
                and math.isfinite(vy)):
            return FAIL_NONFINITE, i
        if px < 0.0 or px > length or py < 0.0 or py > length:
            return FAIL_LEFT, i
        vn[i, 0] = vx
        vn[i, 1] = vy
        xn[i, 0] = px
        xn[i, 1] = py
    return FAIL_NONE, -1


@njit(cache=True)
def advance(k_, x, v, rho, p, e, mass, a, av, de, eps, first, nsteps, hist, rows, pairs,
            scratch):
    """Advance nsteps of the book's leapfrog in place; returns (steps done, fail code,
    failing particle, Verlet rows, pair rows). hist rows get the H_* columns of each step."""
    nt = x.shape[0]
    n_fluid = k_.n_fluid
    dt = k_.dt
    vv = v.copy()
    xn = np.empty((n_fluid, 2))
    vn = np.empty((n_fluid, 2))
    rho_keep = rho.copy()
    p_keep = p.copy()
    for s in range(nsteps):
        is_first = first and s == 0
        for i in range(nt):
            rho_keep[i] = rho[i]
            p_keep[i] = p[i]
        # v_pred = v^{k-1/2} + dt/2 a^{k-1} (v^0 itself at the first step)
        half = 0.0 if is_first else 0.5 * dt
        for i in range(n_fluid):
            vv[i, 0] = v[i, 0] + half * a[i, 0]
            vv[i, 1] = v[i, 1] + half * a[i, 1]
        for i in range(n_fluid, nt):
            vv[i, 0] = v[i, 0]
            vv[i, 1] = v[i, 1]
        rows, pairs, dmin = evaluate(k_, x, vv, rho, p, mass, rows, pairs, scratch, a, av, de,
                                     eps)
        kick = 0.5 * dt if is_first else dt
        code, bad = kick_drift_check(x, v, a, av, kick, dt, n_fluid, k_.length, xn, vn)
        if code != FAIL_NONE:
            for i in range(nt):
                rho[i] = rho_keep[i]
                p[i] = p_keep[i]
            return s, code, bad, rows, pairs
        ke = 0.0
        vmax = 0.0
        rmin = math.inf
        rmax = -math.inf
        for i in range(n_fluid):
            x[i, 0] = xn[i, 0]
            x[i, 1] = xn[i, 1]
            v[i, 0] = vn[i, 0]
            v[i, 1] = vn[i, 1]
            e[i] += kick * de[i]
            sp2 = vn[i, 0] ** 2 + vn[i, 1] ** 2
            ke += 0.5 * mass[i] * sp2
            vmax = max(vmax, math.sqrt(sp2))
            rmin = min(rmin, rho[i])
            rmax = max(rmax, rho[i])
        hist[s, H_KE] = ke
        hist[s, H_VMAX] = vmax
        hist[s, H_RHO_MIN] = rmin
        hist[s, H_RHO_MAX] = rmax
        hist[s, H_DMIN] = dmin
    return nsteps, FAIL_NONE, -1, rows, pairs


class Stepper:
    """The state of one `paper` run between chunks of steps (particles in the loop's order)."""

    def __init__(self, state: Particles, params: SchemeParams) -> None:
        n = state.n_total
        self.state = state
        self.k = constants(state, params)
        self.a = np.zeros((n, 2))
        self.av = np.zeros((n, 2))
        self.de = np.zeros(n)
        self.eps = np.zeros((n, 3))
        self.rows = new_verlet_rows(n, 32)
        self.pairs = new_pair_rows(n, 0)  # sized at the first evaluation
        self.scratch = new_scratch(n)

    def advance(self, first: bool, nsteps: int, hist: np.ndarray) -> tuple[int, int, int]:
        """Run nsteps (the first one being step 1 when ``first``); (done, fail code, particle)."""
        s = self.state
        done, code, bad, self.rows, self.pairs = advance(
            self.k, s.x, s.v, s.rho, s.p, s.e, s.mass, self.a, self.av, self.de, self.eps,
            bool(first), int(nsteps), hist, self.rows, self.pairs, self.scratch)
        return done, code, bad

    def snapshot_extra(self) -> dict[str, np.ndarray]:
        """Arrays beyond x, v, rho, p that a snapshot stores (none for `paper`)."""
        return {}
