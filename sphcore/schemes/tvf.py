"""The `tvf` scheme as the object the run loop calls: its facts, stability limits, `auto`
sound speed and time step, and the Stepper that runs kick-drift-kick with the transport
velocity, compiled as tvf_stepping.advance around tvf_equations.evaluate.

Start: u = u~ = 0, evaluate a and a^b at the initial positions. Each step (TVF.md):
1. u <- u + dt/2 a;  2. u~ <- u + dt/2 a^b (a^b of the previous evaluation);  3. x <- x + dt u~;
4. evaluate at the new x (u of 1, u~ of 2 in the artificial stress);  5. u <- u + dt/2 a.
The reported velocity is u after step 5 (the momentum velocity).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..params import TVFParams
from ..solver.particles import Particles

if TYPE_CHECKING:
    from .tvf_equations import TVFConstants

# The compiled stepping (tvf_equations: evaluate and kick-drift-kick around it) is imported
# when a run starts, not with this module: writing an initial layout needs only the facts
# and limits below, and importing Numba cost each of those jobs 0.3-0.5 s (measured).

NAME = "tvf"
PARAMS = TVFParams
HISTORY = ("time", "kinetic_energy", "max_speed", "rho_min", "rho_max", "min_distance",
           "fluid_in_walls")
SNAPSHOT_FIELDS = ("x", "v", "rho", "p", "transport_velocity")
WALLS = "lattice"  # four layers of dummy particles on the continued lattice (cavity.walls)
WALL_LAYERS = 4
KERNEL_SUPPORT = 3.0  # in units of h: the quintic's (solver.kernels.QUINTIC_SUPPORT; tested)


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
    from .tvf_equations import TVFConstants

    n = round(math.sqrt(state.n_fluid))
    c0 = params.c0(n)
    return TVFConstants(
        int(state.n_fluid), float(state.h), float(state.mass[0]), float(params.rho0),
        float(params.nu), float(c0), float(params.rho0 * c0 * c0), float(params.p_background(n)),
        float(params.viscous_eps), float(params.length), float(resolved_dt(params, n)),
        float(WALL_LAYERS * state.spacing))


class Stepper:
    """The state of one `tvf` run between chunks of steps (particles in the loop's order)."""

    def __init__(self, state: Particles, params: TVFParams) -> None:
        from ..solver.neighbours import new_pair_rows, new_verlet_rows
        from .tvf_stepping import advance

        n = state.n_total
        self._advance = advance  # the compiled kick-drift-kick, imported with the run (see above)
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
        import numba  # loaded with the compiled loop already

        s = self.state
        done, code, bad, self.rows, self.pairs = self._advance(
            self.k, s.x, s.v, self.ut, s.rho, s.p, s.mass, self.a, self.ab, bool(first),
            int(nsteps), hist, self.rows, self.pairs, self.vol, self.dmin, self.u_ghost,
            self.stress, numba.get_num_threads() > 1)
        return done, code, bad

    def snapshot_extra(self) -> dict[str, np.ndarray]:
        """The transport velocity u~ [m/s] beside x, v (= u), rho, p."""
        return {"transport_velocity": self.ut}
