"""What every scheme's parameters share (the physics L, U, rho0, eta and their checks) and the
case specification. A leaf: imports nothing from sphcore.

All values are SI. A scheme's parameter set (``sphcore/schemes/<name>/params.py``) is a frozen
dataclass built on ``RunParams``, so that a run's parameters are one value that can be hashed,
stored as JSON in the run file and passed to Snakemake as ``params:``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any

DISTRIBUTIONS = ("regular", "pseudorandom", "random")
STARTS = ("layout", "relaxed", "packed")
BOUNDARIES = ("reflect", "none")  # how pseudo-random shifts treat the d/2 margin to the walls


def check_number(name: str, value: Any, *, positive: bool = True, integer: bool = False,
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


class RunParams:
    """Shared behaviour of the frozen per-scheme parameter sets (each a dataclass with at
    least length, lid_speed, rho0, eta and scheme)."""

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
