"""The `tvf` scheme's parameters (SI units; docs/schemes/tvf.md): None means `auto`, resolved
per resolution; and its sensitivity variants' changes."""

from __future__ import annotations

from dataclasses import dataclass

from sphcore.params import RunParams, check_number
from sphcore.schemes.auto_step import AutoSoundSpeed


@dataclass(frozen=True)
class TVFParams(RunParams, AutoSoundSpeed):
    """Physics and numerics of one `tvf` run (SI units; docs/schemes/tvf.md). None means `auto`."""

    length: float = 1e-3  # cavity side L [m]
    lid_speed: float = 1e-3  # lid velocity U [m/s]
    rho0: float = 1000.0  # reference density [kg/m^3]
    eta: float = 1e-3  # dynamic viscosity [Pa s]
    sound_speed: float | None = None  # c0 [m/s]; auto: 10 U max(1, sqrt(n/Re))
    background_pressure: float | None = None  # p_b [Pa]; auto: p0 = rho0 c0^2
    dt: float | None = None  # time step [s]; auto: min(0.25 h/(c0 + U), 0.125 h^2/nu)
    t_end: float = 0.15  # end time [s] (the paper's 7500 x 2e-5 s)
    steps: int | None = None  # time steps; when set, replaces ceil(t_end / dt)
    h_factor: float = 1.0  # smoothing length h = h_factor * spacing
    viscous_eps: float = 0.01  # the 0.01 h^2 regularising r^2 in the viscous term
    scheme: str = "tvf"
    kernel: str = "quintic_spline"

    def __post_init__(self) -> None:
        for name in ("length", "lid_speed", "rho0", "eta", "t_end", "h_factor", "viscous_eps"):
            check_number(name, getattr(self, name))
        for name in ("sound_speed", "background_pressure", "dt"):
            check_number(name, getattr(self, name), optional=True)
        check_number("steps", self.steps, integer=True, optional=True)
        if self.scheme != "tvf":
            raise ValueError(f"parameter 'scheme' of TVFParams must be 'tvf', got "
                             f"{self.scheme!r}")
        if self.kernel != "quintic_spline":
            raise ValueError(f"parameter 'kernel' must be 'quintic_spline' for the tvf scheme, "
                             f"got {self.kernel!r}")

    def p_background(self, n: int) -> float:
        """Background pressure p_b [Pa]: the set value, or p0 = rho0 c0^2."""
        if self.background_pressure is not None:
            return float(self.background_pressure)
        return self.rho0 * self.c0(n) ** 2


def c0_half(base: TVFParams, n: int) -> TVFParams:
    """The sound speed at half the `auto` value (or the set one)."""
    return base.replace(sound_speed=0.5 * base.c0(n))


def c0_double(base: TVFParams, n: int) -> TVFParams:
    """The sound speed at twice the `auto` value (or the set one)."""
    return base.replace(sound_speed=2.0 * base.c0(n))
