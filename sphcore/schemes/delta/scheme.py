"""The `delta` scheme as the object the run loop calls: its facts, stability limits, `auto`
sound speed and time step, and the Stepper that runs the symplectic step (stepping.advance
around equations.evaluate; docs/schemes/delta.md).

Start: u = 0, rho = rho0, the lid moving at U from t = 0. The velocity and density reported
after step s are u^{s}, rho^{s} of the full update; p is that density's.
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
from sphcore.schemes.delta.params import DeltaParams
from sphcore.solver.particles import Particles

if TYPE_CHECKING:
    from sphcore.schemes.delta.equations import DeltaConstants

# The compiled stepping is imported when a run starts, not with this module: writing an
# initial layout needs only the facts and limits below, without Numba.

NAME = "delta"
PARAMS = DeltaParams
HISTORY = ("time", "kinetic_energy", "max_speed", "rho_min", "rho_max", "min_distance",
           "fluid_in_walls")
SNAPSHOT_FIELDS = ("x", "v", "rho", "p")
WALLS = "lattice"  # four layers of dummy particles on the continued lattice (cavity.walls)
WALL_LAYERS = 4
KERNEL_SUPPORT = 2.0  # in units of h: the Wendland C2's (solver.kernels.WENDLAND_SUPPORT)


def timestep_limits(params: DeltaParams, n: int) -> dict[str, float]:
    """Time-step limits [s] with h = h_factor L/n: acoustic 0.25 h/(c0 + U) and viscous
    0.125 h^2/nu (docs/schemes/delta.md, "Time stepping")."""
    return acoustic_and_viscous_limits(params, n)


def resolved_dt(params: DeltaParams, n: int) -> float:
    """The time step [s]: the set dt, or the smallest stability limit (`auto`)."""
    return set_or_smallest(params.dt, timestep_limits(params, n))


def resolved_steps(params: DeltaParams, n: int) -> int:
    """Steps of a run: the set steps, or ceil(t_end / dt)."""
    return set_or_covering(params.steps, params.t_end, resolved_dt(params, n))


def sound_speed(params: DeltaParams, n: int) -> float:
    """The sound speed c0 [m/s] at n x n: the set value or `auto`."""
    return params.c0(n)


def describe(p: DeltaParams, f: Callable[[float], str]) -> list[tuple[str, str]]:
    """The scheme in a few (topic, sentence) lines with the values used, for the report;
    ``f`` formats a number."""
    c0 = "auto: 10U max(1, √(n/Re))" if p.sound_speed is None else f"{f(p.sound_speed)} m/s"
    dt = "auto: min(0.25h/(c0 + U), 0.125h²/ν)" if p.dt is None else f"{f(p.dt)} s"
    return [
        ("Kernel", f"Wendland C2, support 2h, h = {f(p.h_factor)} Δ; m = ρ0Δ²."),
        ("Density", f"continuity equation from ρ = ρ0, with Molteni–Colagrossi density "
                    f"diffusion δ = {f(p.delta)} between fluid particles."),
        ("Pressure", f"p = c0²(ρ − ρ0), sound speed c0 {c0}."),
        ("Viscosity", f"laminar term 4ν F u_ij / ((ρ_i + ρ_j)(r² + {f(p.viscous_eps)} h²)); "
                      "no artificial viscosity."),
        ("Walls", "generalised wall condition as tvf: four layers of dummy particles, "
                  "Shepard pressure, no-slip ghost velocity 2u_w − û."),
        ("Particles", "move with their velocity: no XSPH, no shifting, no background "
                      "pressure."),
        ("Time", f"DualSPHysics's symplectic scheme, two evaluations per step; dt {dt}; "
                 f"t_end = {f(p.t_end)} s" + (f", {p.steps} steps" if p.steps else "") + "."),
    ]


def constants(state: Particles, params: DeltaParams) -> DeltaConstants:
    """The compiled loop's constants at this resolution (scalars cast: one specialisation)."""
    from sphcore.schemes.delta.equations import DeltaConstants

    n = round(math.sqrt(state.n_fluid))
    return DeltaConstants(
        int(state.n_fluid), float(state.h), float(state.mass[0]), float(params.rho0),
        float(params.nu), float(params.c0(n)), float(params.delta), float(params.viscous_eps),
        float(params.length), float(resolved_dt(params, n)), float(WALL_LAYERS * state.spacing))


class Stepper:
    """The state of one `delta` run between chunks of steps (particles in the loop's order)."""

    def __init__(self, state: Particles, params: DeltaParams) -> None:
        from sphcore.schemes.delta.stepping import advance
        from sphcore.solver.neighbours import new_pair_rows, new_verlet_rows

        n = state.n_total
        self._advance = advance  # the compiled symplectic step, imported with the run
        self.state = state
        self.k = constants(state, params)
        self.a = np.zeros((n, 2))
        self.drho = np.zeros(n)
        self.rows = new_verlet_rows(n, 64)
        self.pairs = new_pair_rows(n, 0)  # sized at the first evaluation
        self.dmin = np.zeros(n)
        self.u_ghost = np.zeros((n, 2))

    def advance(self, first: bool, nsteps: int, hist: np.ndarray) -> tuple[int, int, int]:
        """Run nsteps (evaluating the start first when ``first``); (done, fail code, particle)."""
        import numba  # loaded with the compiled loop already

        s = self.state
        done, code, bad, self.rows, self.pairs = self._advance(
            self.k, s.x, s.v, s.rho, s.p, s.mass, self.a, self.drho, bool(first), int(nsteps),
            hist, self.rows, self.pairs, self.dmin, self.u_ghost, numba.get_num_threads() > 1)
        return done, code, bad

    def snapshot_extra(self) -> dict[str, np.ndarray]:
        """Arrays beyond x, v, rho, p that a snapshot stores (none: rho is the evolving
        density)."""
        return {}
