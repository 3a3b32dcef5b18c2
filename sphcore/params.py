"""Every physical and numerical constant of a run, with the paper's values as defaults.

All values are SI. ``SchemeParams`` is frozen so that a run's parameter set is one value that can
be hashed, stored as JSON in the run file and passed to Snakemake as ``params:``.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any

DISTRIBUTIONS = ("regular", "pseudorandom", "random")
SCHEMES = ("paper",)
KERNELS = ("cubic_spline",)
BOUNDARIES = ("reflect", "none")  # how pseudo-random shifts treat the d/2 margin to the walls


@dataclass(frozen=True)
class SchemeParams:
    """Physics and numerics of one cavity run (SI units)."""

    length: float = 1e-3  # cavity side L [m]
    lid_speed: float = 1e-3  # lid velocity V [m/s]
    rho0: float = 1000.0  # reference density [kg/m^3]
    eta: float = 1e-3  # dynamic viscosity [Pa s]
    sound_speed: float = 0.01  # c in p = c^2 rho [m/s]
    dt: float = 2e-5  # time step [s]
    steps: int = 7500  # number of time steps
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
        positive = ("length", "rho0", "eta", "sound_speed", "dt", "h_factor", "wall_r0_factor")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value > 0):
                raise ValueError(f"parameter '{name}' must be a positive number, got {value!r}")
        if not (isinstance(self.steps, int) and self.steps >= 1):
            raise ValueError(f"parameter 'steps' must be an integer >= 1, got {self.steps!r}")
        if not 0 <= self.xsph_eps < 1:
            raise ValueError(f"parameter 'xsph_eps' must be in [0, 1), got {self.xsph_eps!r}")
        if self.wall_strength < 0:
            raise ValueError(f"parameter 'wall_strength' must be >= 0, got {self.wall_strength!r}")
        if not self.wall_p1 > self.wall_p2 > 0:
            raise ValueError("parameters 'wall_p1' > 'wall_p2' > 0 are required for a "
                             "repulsive wall")
        if self.scheme not in SCHEMES:
            raise ValueError(f"parameter 'scheme' must be one of {SCHEMES}, got {self.scheme!r}")
        if self.kernel not in KERNELS:
            raise ValueError(f"parameter 'kernel' must be one of {KERNELS}, got {self.kernel!r}")

    @property
    def nu(self) -> float:
        """Kinematic viscosity eta/rho0 [m^2/s]."""
        return self.eta / self.rho0

    @property
    def reynolds(self) -> float:
        """Re = V L / nu."""
        return self.lid_speed * self.length / self.nu

    def replace(self, **changes: Any) -> SchemeParams:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> SchemeParams:
        """Build from a mapping; an unknown key is an error that names it."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(
                f"unknown scheme parameter(s) {unknown}; known parameters: {sorted(known)}"
            )
        return cls(**values)


@dataclass(frozen=True)
class CaseSpec:
    """One initial configuration: distribution x resolution x seed."""

    distribution: str
    n: int  # fluid particles per side (n x n in all)
    seed: int = 1
    jitter: float = 0.3  # pseudo-random shift, fraction of the spacing
    boundary: str = "reflect"  # pseudo-random shifts mirrored to stay d/2 off the walls, or "none"

    def __post_init__(self) -> None:
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(
                f"distribution must be one of {DISTRIBUTIONS}, got {self.distribution!r}"
            )
        if not (isinstance(self.n, int) and self.n >= 2):
            raise ValueError(f"n (particles per side) must be an integer >= 2, got {self.n!r}")
        if not 0 <= self.jitter < 1:
            raise ValueError(f"jitter must be in [0, 1), got {self.jitter!r}")
        if self.boundary not in BOUNDARIES:
            raise ValueError(f"boundary must be one of {BOUNDARIES}, got {self.boundary!r}")

    @property
    def layout_key(self) -> str:
        """Key for the random stream: a relaxed twin shares its parent's initial layout."""
        return f"{self.distribution}_{self.n}"
