"""The `tvf` scheme as the object the run loop calls: its facts, stability limits, `auto`
sound speed and time step, and the Stepper that runs kick-drift-kick with the transport
velocity, compiled as tvf_stepping.advance around tvf_equations.evaluate.

Start: u = u~ = 0, evaluate a and a^b at the initial positions. Each step (docs/schemes/tvf.md):
1. u <- u + dt/2 a;  2. u~ <- u + dt/2 a^b (a^b of the previous evaluation);  3. x <- x + dt u~;
4. evaluate at the new x (u of 1, u~ of 2 in the artificial stress);  5. u <- u + dt/2 a.
The reported velocity is u after step 5 (the momentum velocity).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from sphcore.schemes.auto_step import (
    acoustic_and_viscous_limits,
    set_or_covering,
    set_or_smallest,
)
from sphcore.schemes.tvf.params import TVFParams
from sphcore.solver.particles import Particles

if TYPE_CHECKING:
    from sphcore.schemes.tvf.equations import TVFConstants

# The compiled stepping (tvf_equations: evaluate and kick-drift-kick around it) is imported
# when a run starts, not with this module: writing an initial layout needs only the facts
# and limits below, and importing Numba slowed each of those jobs (docs/performance.md).

NAME = "tvf"
PARAMS = TVFParams
HISTORY = ("time", "kinetic_energy", "max_speed", "rho_min", "rho_max", "min_distance",
           "fluid_in_walls")
SNAPSHOT_FIELDS = ("x", "v", "rho", "p", "transport_velocity")
WALLS = "lattice"  # four layers of dummy particles on the continued lattice (cavity.walls)
WALL_LAYERS = 4
KERNEL_SUPPORT = 3.0  # in units of h: the quintic's (solver.kernels.QUINTIC_SUPPORT; tested)


def timestep_limits(params: TVFParams, n: int) -> dict[str, float]:
    """Time-step limits [s] with h = h_factor L/n: acoustic 0.25 h/(c0 + U) and viscous
    0.125 h^2/nu (docs/schemes/tvf.md, "Time stepping")."""
    return acoustic_and_viscous_limits(params, n)


def resolved_dt(params: TVFParams, n: int) -> float:
    """The time step [s]: the set dt, or the smallest stability limit (`auto`)."""
    return set_or_smallest(params.dt, timestep_limits(params, n))


def resolved_steps(params: TVFParams, n: int) -> int:
    """Steps of a run: the set steps, or ceil(t_end / dt)."""
    return set_or_covering(params.steps, params.t_end, resolved_dt(params, n))


def constants(state: Particles, params: TVFParams) -> TVFConstants:
    """The compiled loop's constants at this resolution (scalars cast: one specialisation)."""
    from sphcore.schemes.tvf.equations import TVFConstants

    n = round(math.sqrt(state.n_fluid))
    c0 = params.c0(n)
    return TVFConstants(
        int(state.n_fluid), float(state.h), float(state.mass[0]), float(params.rho0),
        float(params.nu), float(c0), float(params.rho0 * c0 * c0), float(params.p_background(n)),
        float(params.viscous_eps), float(params.length), float(resolved_dt(params, n)),
        float(WALL_LAYERS * state.spacing))


def sound_speed(params: TVFParams, n: int) -> float:
    """The sound speed c0 [m/s] at n x n: the set value or `auto`."""
    return params.c0(n)


def describe(p: TVFParams, f: Callable[[float], str]) -> list[tuple[str, str]]:
    """The scheme in a few (topic, sentence) lines with the values used, for the report;
    ``f`` formats a number."""
    c0 = "auto: 10U max(1, √(n/Re))" if p.sound_speed is None else f"{f(p.sound_speed)} m/s"
    dt = "auto: min(0.25h/(c0 + U), 0.125h²/ν)" if p.dt is None else f"{f(p.dt)} s"
    pb = "ρ0c0²" if p.background_pressure is None else f"{f(p.background_pressure)} Pa"
    return [
        ("Kernel", f"quintic spline, support 3h, h = {f(p.h_factor)} Δ; m = ρ0Δ²."),
        ("Density", "number-density summation ρᵢ = m Σⱼ Wᵢⱼ (self included): the "
                    "density varies."),
        ("Pressure", f"p = c0²(ρ − ρ0), sound speed c0 {c0} (45U–89U at 20²–80², "
                     "Re = 1)."),
        ("Transport velocity", f"particles move with ũ = u + (dt/2) a_b, a background "
                               f"pressure p_b = {pb} evening out the spacing; "
                               "artificial stress A = ρu(ũ − u) in the momentum "
                               "equation."),
        ("Viscosity", f"laminar (Morris-type) term with the harmonic-mean viscosity "
                      f"and r² + {f(p.viscous_eps)} h² in the denominator."),
        ("Walls", "generalised wall condition: four layers of dummy particles on the "
                  "lattice outside the box, pressure extrapolated from the fluid, "
                  "no-slip ghost velocity 2u_w − û; no wall force, no XSPH."),
        ("Time", f"kick-drift-kick; dt {dt}; t_end = {f(p.t_end)} s"
                 + (f", {p.steps} steps" if p.steps else "") + "."),
    ]


class Stepper:
    """The state of one `tvf` run between chunks of steps (particles in the loop's order)."""

    def __init__(self, state: Particles, params: TVFParams) -> None:
        from sphcore.schemes.tvf.stepping import advance
        from sphcore.solver.neighbours import new_pair_rows, new_verlet_rows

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
