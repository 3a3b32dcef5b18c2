"""Parameters with units and defaults: every constant of a run (the paper's values as
defaults) and the case specification. A leaf: imports nothing from sphcore.

All values are SI. ``SchemeParams`` is frozen so that a run's parameter set is one value that can
be hashed, stored as JSON in the run file and passed to Snakemake as ``params:``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any

DISTRIBUTIONS = ("regular", "pseudorandom", "random")
SCHEMES = ("paper", "tvf")
STARTS = ("layout", "relaxed", "packed")
BOUNDARIES = ("reflect", "none")  # how pseudo-random shifts treat the d/2 margin to the walls


def _number(name: str, value: Any, *, positive: bool = True, integer: bool = False,
            optional: bool = False) -> None:
    """Raise ValueError naming the parameter unless ``value`` is a finite (positive) number
    (an integer when ``integer``; None allowed when ``optional``)."""
    if value is None and optional:
        return
    if integer:
        ok = isinstance(value, int) and not isinstance(value, bool)
        what = "an integer"
    else:
        ok = isinstance(value, int | float) and not isinstance(value, bool) and \
            math.isfinite(value)
        what = "a finite number"
    if ok and positive:
        ok = value > 0
        what += " > 0"
    if not ok:
        hint = " (write 7500, not 7500.0)" if integer and isinstance(value, float) else ""
        raise ValueError(f"parameter '{name}' must be {what}, got {value!r}{hint}")


class _Params:
    """Shared behaviour of the frozen per-scheme parameter sets."""

    @property
    def nu(self) -> float:
        """Kinematic viscosity eta/rho0 [m^2/s]."""
        return self.eta / self.rho0

    @property
    def reynolds(self) -> float:
        """Re = U L / nu."""
        return self.lid_speed * self.length / self.nu

    def replace(self, **changes: Any) -> Any:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Any:
        """Build from a mapping; an unknown key is an error that names it."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown {cls.__name__} parameter(s) {unknown}; known parameters: "
                             f"{sorted(known)}")
        return cls(**values)


@dataclass(frozen=True)
class SchemeParams(_Params):
    """Physics and numerics of one `paper` run (SI units; docs/formulation.md)."""

    length: float = 1e-3  # cavity side L [m]
    lid_speed: float = 1e-3  # lid velocity V [m/s]
    rho0: float = 1000.0  # reference density [kg/m^3]
    eta: float = 1e-3  # dynamic viscosity [Pa s]
    sound_speed: float = 0.01  # c in p = c^2 rho [m/s]
    dt: float = 2e-5  # time step [s]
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
        for name in ("length", "lid_speed", "rho0", "eta", "sound_speed", "dt", "h_factor",
                     "wall_r0_factor"):
            _number(name, getattr(self, name))
        _number("t_end", self.t_end, optional=True)
        _number("steps", self.steps, integer=True)
        _number("e0", self.e0, positive=False)
        _number("wall_strength", self.wall_strength, positive=False)
        _number("xsph_eps", self.xsph_eps, positive=False)
        if not 0 <= self.xsph_eps < 1:
            raise ValueError(f"parameter 'xsph_eps' must be in [0, 1), got {self.xsph_eps!r}")
        if self.wall_strength < 0:
            raise ValueError(f"parameter 'wall_strength' must be >= 0, got {self.wall_strength!r}")
        _number("wall_p1", self.wall_p1, integer=True)
        _number("wall_p2", self.wall_p2, integer=True)
        if not self.wall_p1 > self.wall_p2:
            raise ValueError(f"parameter 'wall_p1' ({self.wall_p1}) must exceed 'wall_p2' "
                             f"({self.wall_p2}) for a repulsive wall")
        if self.scheme != "paper":
            raise ValueError(f"parameter 'scheme' of SchemeParams must be 'paper', got "
                             f"{self.scheme!r}")
        if self.kernel != "cubic_spline":
            raise ValueError(f"parameter 'kernel' must be 'cubic_spline' for the paper scheme, "
                             f"got {self.kernel!r}")

    @property
    def run_steps(self) -> int:
        """Steps of a run: ceil(t_end/dt) when t_end is set, else ``steps``."""
        if self.t_end is None:
            return self.steps
        return max(1, math.ceil(self.t_end / self.dt - 1e-9))


PaperParams = SchemeParams


@dataclass(frozen=True)
class TVFParams(_Params):
    """Physics and numerics of one `tvf` run (SI units; TVF.md). None means `auto`."""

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
            _number(name, getattr(self, name))
        for name in ("sound_speed", "background_pressure", "dt"):
            _number(name, getattr(self, name), optional=True)
        _number("steps", self.steps, integer=True, optional=True)
        if self.scheme != "tvf":
            raise ValueError(f"parameter 'scheme' of TVFParams must be 'tvf', got "
                             f"{self.scheme!r}")
        if self.kernel != "quintic_spline":
            raise ValueError(f"parameter 'kernel' must be 'quintic_spline' for the tvf scheme, "
                             f"got {self.kernel!r}")

    def c0(self, n: int) -> float:
        """Sound speed [m/s] at n x n: the set value, or auto 10 U max(1, sqrt(n/Re))."""
        if self.sound_speed is not None:
            return float(self.sound_speed)
        return 10.0 * self.lid_speed * max(1.0, math.sqrt(n / self.reynolds))

    def p_background(self, n: int) -> float:
        """Background pressure p_b [Pa]: the set value, or p0 = rho0 c0^2."""
        if self.background_pressure is not None:
            return float(self.background_pressure)
        return self.rho0 * self.c0(n) ** 2


PARAMS_BY_SCHEME = {"paper": SchemeParams, "tvf": TVFParams}


def params_from_dict(values: dict[str, Any]) -> SchemeParams | TVFParams:
    """The parameter set of the scheme named by values['scheme'] (default 'paper')."""
    name = values.get("scheme", "paper")
    if name not in PARAMS_BY_SCHEME:
        raise ValueError(f"parameter 'scheme' must be one of {SCHEMES}, got {name!r}")
    return PARAMS_BY_SCHEME[name].from_dict(values)


@dataclass(frozen=True)
class CaseSpec:
    """One initial configuration: distribution x resolution x seed, its start and its id.

    ``case_id`` is built once by the case table (study.case_table) and carried from there;
    empty, it defaults to ``{distribution}_{n}`` (plus ``_{start}`` for a prepared start).
    """

    distribution: str
    n: int  # fluid particles per side (n x n in all)
    seed: int = 1
    jitter: float = 0.3  # pseudo-random shift, fraction of the spacing
    boundary: str = "reflect"  # pseudo-random shifts mirrored to stay d/2 off the walls, or "none"
    start: str = "layout"  # "layout" (as generated), "relaxed" (pre-relaxation), "packed"
    case_id: str = ""

    def __post_init__(self) -> None:
        if self.start not in STARTS:
            raise ValueError(f"start must be one of {STARTS}, got {self.start!r}")
        if not self.case_id:
            suffix = "" if self.start == "layout" else f"_{self.start}"
            object.__setattr__(self, "case_id", f"{self.distribution}_{self.n}{suffix}")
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
    def relaxed(self) -> bool:
        return self.start == "relaxed"

    @property
    def layout_key(self) -> str:
        """Key for the random stream: a relaxed twin shares its parent's initial layout."""
        return f"{self.distribution}_{self.n}"
