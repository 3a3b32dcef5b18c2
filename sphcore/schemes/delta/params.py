"""The `delta` scheme's parameters (SI units; docs/schemes/delta.md): None means `auto`,
resolved per resolution; and its sensitivity variants' changes."""

from __future__ import annotations

from dataclasses import dataclass

from sphcore.params import RunParams, check_number
from sphcore.schemes.auto_step import AutoSoundSpeed


@dataclass(frozen=True)
class DeltaParams(RunParams, AutoSoundSpeed):
    """Physics and numerics of one `delta` run (SI units; docs/schemes/delta.md)."""

    length: float = 1e-3  # cavity side L [m]
    lid_speed: float = 1e-3  # lid velocity U [m/s]
    rho0: float = 1000.0  # reference density [kg/m^3]
    eta: float = 1e-3  # dynamic viscosity [Pa s]
    sound_speed: float | None = None  # c0 [m/s]; auto: 10 U max(1, sqrt(n/Re))
    dt: float | None = None  # time step [s]; auto: min(0.25 h/(c0 + U), 0.125 h^2/nu)
    t_end: float = 0.15  # end time [s] (the paper's 7500 x 2e-5 s)
    steps: int | None = None  # time steps; when set, replaces ceil(t_end / dt)
    h_factor: float = 1.5  # smoothing length h = h_factor * spacing
    delta: float = 0.1  # density-diffusion coefficient (Molteni & Colagrossi)
    viscous_eps: float = 0.01  # the 0.01 h^2 regularising r^2 in the viscous term
    scheme: str = "delta"
    kernel: str = "wendland_c2"

    def __post_init__(self) -> None:
        for name in ("length", "lid_speed", "rho0", "eta", "t_end", "h_factor", "viscous_eps"):
            check_number(name, getattr(self, name))
        check_number("delta", self.delta, positive=False)
        if self.delta < 0:
            raise ValueError(f"parameter 'delta' must be >= 0, got {self.delta!r}")
        for name in ("sound_speed", "dt"):
            check_number(name, getattr(self, name), optional=True)
        check_number("steps", self.steps, integer=True, optional=True)
        if self.scheme != "delta":
            raise ValueError(f"parameter 'scheme' of DeltaParams must be 'delta', got "
                             f"{self.scheme!r}")
        if self.kernel != "wendland_c2":
            raise ValueError(f"parameter 'kernel' must be 'wendland_c2' for the delta scheme, "
                             f"got {self.kernel!r}")


def c0_half(base: DeltaParams, n: int) -> DeltaParams:
    """The sound speed at half the `auto` value (or the set one)."""
    return base.replace(sound_speed=0.5 * base.c0(n))


def c0_double(base: DeltaParams, n: int) -> DeltaParams:
    """The sound speed at twice the `auto` value (or the set one)."""
    return base.replace(sound_speed=2.0 * base.c0(n))
