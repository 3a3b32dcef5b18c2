"""What the schemes with an `auto` sound speed and time step share: c0 = 10 U max(1,
sqrt(n/Re)) unless set, the acoustic limit 0.25 h/(c0 + U) and the viscous limit
0.125 h^2/nu, dt the smaller of them unless set, and ceil(t_end/dt) steps unless set
(docs/schemes/tvf.md and docs/schemes/delta.md, "Time stepping")."""

from __future__ import annotations

import math
from typing import Any


class AutoSoundSpeed:
    """A parameter set's sound speed: ``sound_speed`` [m/s] if set (not None), else `auto`."""

    def c0(self, n: int) -> float:
        """Sound speed [m/s] at n x n: the set value, or auto 10 U max(1, sqrt(n/Re))."""
        if self.sound_speed is not None:
            return float(self.sound_speed)
        return 10.0 * self.lid_speed * max(1.0, math.sqrt(n / self.reynolds))


def acoustic_and_viscous_limits(params: Any, n: int) -> dict[str, float]:
    """Time-step limits [s] with h = h_factor L/n: acoustic 0.25 h/(c0 + U), viscous
    0.125 h^2/nu."""
    h = params.h_factor * params.length / n
    return {"acoustic": 0.25 * h / (params.c0(n) + params.lid_speed),
            "viscous": 0.125 * h * h / params.nu}


def set_or_smallest(dt: float | None, limits: dict[str, float]) -> float:
    """The time step [s]: ``dt`` if set, else the smallest stability limit (`auto`)."""
    if dt is not None:
        return float(dt)
    return min(limits.values())


def set_or_covering(steps: int | None, t_end: float, dt: float) -> int:
    """Steps of a run: ``steps`` if set, else ceil(t_end / dt)."""
    if steps is not None:
        return steps
    return max(1, math.ceil(t_end / dt - 1e-9))
