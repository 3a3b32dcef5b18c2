"""The `paper` scheme as the object the run loop calls: its facts, stability limits and
parameters, and the Stepper that runs the book's leapfrog (docs/schemes/paper.md, "Time
stepping"), compiled as paper_stepping.advance around paper_equations.evaluate.

Time level k holds x^k and the half-step velocity v^{k-1/2}. Step s = 1 evaluates at (x^0, v^0)
and sets v^{1/2} = v^0 + dt/2 a^0 + av^0; step s >= 2 (k = s - 1) evaluates at
(x^k, v^{k-1/2} + dt/2 a^{k-1}) and sets v^{k+1/2} = v^{k-1/2} + dt a^k + av^k. Both then move
x^{k+1} = x^k + dt v^{k+1/2}. XSPH's av is added once per step, not multiplied by dt.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from sphcore.schemes.auto_step import set_or_smallest
from sphcore.schemes.paper.params import PaperParams
from sphcore.solver.particles import Particles

if TYPE_CHECKING:
    from sphcore.schemes.paper.equations import PaperConstants

# The compiled stepping (paper_equations: evaluate and the leapfrog around it) is imported
# when a run starts, not with this module: writing an initial layout needs only the facts
# and limits below, and importing Numba slowed each of those jobs (docs/performance.md).

NAME = "paper"
PARAMS = PaperParams
HISTORY = ("time", "kinetic_energy", "max_speed", "rho_min", "rho_max", "min_distance")
SNAPSHOT_FIELDS = ("x", "v", "rho", "p")
WALLS = "lines"  # 8n particles on the wall lines at spacing d/2 (cavity.walls)
KERNEL_SUPPORT = 2.0  # in units of h


def timestep_limits(params: PaperParams, n: int) -> dict[str, float]:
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


def resolved_dt(params: PaperParams, n: int) -> float:
    """The time step of a run [s]: the set dt (the paper's 2e-5 s in its regime), else the
    smallest of the limits at n (another regime; docs/schemes/paper.md)."""
    return set_or_smallest(params.dt, timestep_limits(params, n))


def resolved_steps(params: PaperParams, n: int) -> int:
    """Steps of a run: ceil(t_end/dt) when t_end is set, else params.steps."""
    return params.steps_at(resolved_dt(params, n))


def constants(state: Particles, params: PaperParams) -> PaperConstants:
    """The compiled loop's constants; scalars cast so that one specialisation serves all."""
    from sphcore.schemes.paper.equations import PaperConstants

    return PaperConstants(
        int(state.n_fluid), float(state.h), float(params.rho0), float(params.sound_speed),
        float(params.eta), float(params.wall_r0_factor * state.spacing),
        float(params.wall_strength), int(params.wall_p1), int(params.wall_p2),
        float(params.xsph_eps), float(params.length),
        float(resolved_dt(params, round(math.sqrt(state.n_fluid)))))


def sound_speed(params: PaperParams, n: int) -> float:
    """The sound speed c [m/s] of p = c^2 rho (the same at every n)."""
    return float(params.sound_speed)


def describe(p: PaperParams, f: Callable[[float], str]) -> list[tuple[str, str]]:
    """The scheme in a few (topic, sentence) lines with the values used, for the report;
    ``f`` formats a number."""
    return [
        ("Kernel", f"cubic spline, support 2h, h = {f(p.h_factor)} Δ (Δ = L/n); "
                   "equal masses m = ρ0Δ²."),
        ("Density", "normalised summation; with equal masses it returns ρ0 for ever: "
                    "the density is frozen."),
        ("Pressure", f"p = c²ρ with c = {f(p.sound_speed)} m/s and no reference "
                     "pressure: a uniform background, no short-range repulsion."),
        ("Viscosity", "τ = η ε with the 3-D deviatoric factor −2/3 kept in 2-D; the "
                      "symmetric Σⱼ mⱼ(σᵢ/ρᵢ² + σⱼ/ρⱼ²)·∇W momentum form."),
        ("Walls", f"8n fixed particles on the wall lines at Δ/2, lid at U, plus a "
                  f"Lennard-Jones repulsion ({p.wall_p1}–{p.wall_p2}, D = "
                  f"{f(p.wall_strength)} m²/s², r0 = {f(p.wall_r0_factor)} Δ), no "
                  "reaction on the wall."),
        ("XSPH", f"velocity smoothing ε = {f(p.xsph_eps)} added once per step (not "
                 "× dt), so its diffusivity depends on dt."),
        ("Time", f"the book's leapfrog, fixed dt = {f(p.dt)} s, {p.run_steps} steps "
                 f"(t_end = {f(p.run_steps * p.dt)} s) at every n." if p.dt is not None else
                 "the book's leapfrog; outside the paper's regime dt = min(0.125h²/ν, "
                 f"0.25h/c, 1/ω_wall) at each n, to t_end = {f(p.t_end)} s (a deviation "
                 "from the paper: docs/schemes/paper.md)."),
    ]


class Stepper:
    """The state of one `paper` run between chunks of steps (particles in the loop's order)."""

    def __init__(self, state: Particles, params: PaperParams) -> None:
        from sphcore.schemes.paper.equations import new_scratch
        from sphcore.schemes.paper.stepping import advance
        from sphcore.solver.neighbours import new_pair_rows, new_verlet_rows

        n = state.n_total
        self._advance = advance  # the compiled leapfrog, imported with the run (see above)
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
        import numba  # loaded with the compiled loop already

        s = self.state
        done, code, bad, self.rows, self.pairs = self._advance(
            self.k, s.x, s.v, s.rho, s.p, s.e, s.mass, self.a, self.av, self.de, self.eps,
            bool(first), int(nsteps), hist, self.rows, self.pairs, self.scratch,
            numba.get_num_threads() > 1)
        return done, code, bad

    def snapshot_extra(self) -> dict[str, np.ndarray]:
        """Arrays beyond x, v, rho, p that a snapshot stores (none for `paper`)."""
        return {}
