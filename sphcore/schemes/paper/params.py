"""The `paper` scheme's parameters: every constant of a run, the paper's values as defaults
(SI units; docs/schemes/paper.md), and its sensitivity variants' changes."""

from __future__ import annotations

import math
from dataclasses import dataclass

from sphcore.params import RunParams, check_number


@dataclass(frozen=True)
class PaperParams(RunParams):
    """Physics and numerics of one `paper` run (SI units; docs/schemes/paper.md)."""

    length: float = 1e-3  # cavity side L [m]
    lid_speed: float = 1e-3  # lid velocity V [m/s]
    rho0: float = 1000.0  # reference density [kg/m^3]
    eta: float = 1e-3  # dynamic viscosity [Pa s]
    sound_speed: float = 0.01  # c in p = c^2 rho [m/s]
    dt: float | None = 2e-5  # time step [s]; None: the smallest stability limit (another regime)
    steps: int = 7500  # number of time steps
    t_end: float | None = None  # end time [s]; when set, steps = ceil(t_end / dt)
    h_factor: float = 1.0  # smoothing length h = h_factor * spacing
    xsph_eps: float = 0.3  # XSPH coefficient, added once per step (not x dt)
    wall_r0_factor: float = 0.5  # wall-force cut-off r0 = factor * spacing
    wall_strength: float = 1e-2  # D in the Lennard-Jones wall force [m^2/s^2]
    wall_p1: int = 12  # repulsive exponent
    wall_p2: int = 4  # attractive exponent
    e0: float = 357.1  # initial specific internal energy [J/kg]
    scheme: str = "paper"
    kernel: str = "cubic_spline"

    def __post_init__(self) -> None:
        for name in ("length", "lid_speed", "rho0", "eta", "sound_speed", "h_factor",
                     "wall_r0_factor"):
            check_number(name, getattr(self, name))
        check_number("dt", self.dt, optional=True)
        check_number("t_end", self.t_end, optional=True)
        check_number("steps", self.steps, integer=True)
        check_number("e0", self.e0, positive=False)
        check_number("wall_strength", self.wall_strength, positive=False)
        check_number("xsph_eps", self.xsph_eps, positive=False)
        if not 0 <= self.xsph_eps < 1:
            raise ValueError(f"parameter 'xsph_eps' must be in [0, 1), got {self.xsph_eps!r}")
        if self.wall_strength < 0:
            raise ValueError(f"parameter 'wall_strength' must be >= 0, got {self.wall_strength!r}")
        check_number("wall_p1", self.wall_p1, integer=True)
        check_number("wall_p2", self.wall_p2, integer=True)
        if not self.wall_p1 > self.wall_p2:
            raise ValueError(f"parameter 'wall_p1' ({self.wall_p1}) must exceed 'wall_p2' "
                             f"({self.wall_p2}) for a repulsive wall")
        if self.scheme != "paper":
            raise ValueError(f"parameter 'scheme' of PaperParams must be 'paper', got "
                             f"{self.scheme!r}")
        if self.kernel != "cubic_spline":
            raise ValueError(f"parameter 'kernel' must be 'cubic_spline' for the paper scheme, "
                             f"got {self.kernel!r}")

    @property
    def run_steps(self) -> int:
        """Steps of a run with the set dt: ceil(t_end/dt) when t_end is set, else ``steps``
        (with dt unset, scheme.resolved_steps knows the resolution's dt)."""
        return self.steps_at(self.dt)

    def steps_at(self, dt: float | None) -> int:
        """Steps of a run at time step ``dt`` [s]: ceil(t_end/dt) when t_end is set, else
        ``steps``."""
        if self.t_end is None:
            return self.steps
        if dt is None:
            raise ValueError("parameter 'dt' is unset: the steps follow from the resolution's "
                             "time step (scheme.resolved_steps)")
        return max(1, math.ceil(self.t_end / dt - 1e-9))


def dt_half(base: PaperParams, n: int) -> PaperParams:
    """dt / 2 over the same physical time, XSPH unchanged."""
    return base.replace(dt=base.dt / 2, steps=2 * base.run_steps, t_end=None)


def dt_half_xsph_half(base: PaperParams, n: int) -> PaperParams:
    """dt / 2 and eps_X / 2 over the same physical time (XSPH smoothing per unit time as the
    paper's)."""
    return dt_half(base, n).replace(xsph_eps=base.xsph_eps / 2)
