"""What a run carries from one chunk of steps to the next, as named arrays, so that a run can
stop after any chunk and continue later with the same bits.

The carried state is the particles' evolving fields (in the loop's order) and every array a
scheme's Stepper holds: the accelerations and rates of the last evaluation, the Verlet rows
with their reference positions and width, the pair rows, scratch. A Stepper keeps no other
evolving state between chunks (its constants follow from the parameters; the bit-for-bit
resume tests of every scheme hold it to that). Arrays are taken by attribute, so a scheme
that adds an array is checkpointed without a change here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from sphcore.solver.particles import Particles

PARTICLE_FIELDS = ("x", "v", "rho", "p", "e")  # mass, h and spacing never change


@dataclass
class Saved:
    """A run after ``done`` steps: the carried arrays, the history rows of those steps, the
    snapshots taken so far (step, fields) and the wall time spent [s]."""

    done: int
    arrays: dict[str, np.ndarray]
    history: np.ndarray
    snapshots: list[tuple[int, dict[str, np.ndarray]]] = field(default_factory=list)
    wall_seconds: float = 0.0


class Checkpoint(Protocol):
    """Where a run keeps its Saved state: ``every`` steps, ``load`` (None: start afresh) and
    ``save`` (files.checkpoints.CheckpointFile on disk)."""

    every: int

    def load(self) -> Saved | None: ...

    def save(self, saved: Saved) -> None: ...


def _array_tuple(value: Any) -> bool:
    return (isinstance(value, tuple) and hasattr(value, "_fields") and len(value) > 0
            and all(isinstance(v, np.ndarray) for v in value))


def held_arrays(holder: Any, prefix: str = "") -> dict[str, np.ndarray]:
    """The arrays an object holds as attributes, by name ("a", "rows/cand", ...: a named tuple
    of arrays, such as Verlet rows, by its fields), with ``prefix``; the arrays, not copies."""
    out = {}
    for name, value in vars(holder).items():
        if isinstance(value, np.ndarray):
            out[f"{prefix}{name}"] = value
        elif _array_tuple(value):
            out.update({f"{prefix}{name}/{f}": arr
                        for f, arr in zip(value._fields, value, strict=True)})
    return out


def put_held_arrays(holder: Any, arrays: dict[str, np.ndarray], prefix: str = "") -> None:
    """Set the arrays ``held_arrays`` names from ``arrays`` (C-contiguous copies where
    needed); the names must be the same set, and each array of the same dtype and rank."""
    fresh = held_arrays(holder, prefix)
    mine = {k: v for k, v in arrays.items() if k.startswith(prefix)}
    if set(fresh) != set(mine):
        raise ValueError(f"the saved arrays differ from this run's in "
                         f"{sorted(set(fresh) ^ set(mine))[0]!r}")
    for name, arr in mine.items():
        if arr.dtype != fresh[name].dtype or arr.ndim != fresh[name].ndim:
            raise ValueError(f"the saved array {name!r} is {arr.dtype} {arr.shape}, this run's "
                             f"{fresh[name].dtype} {fresh[name].shape}")
    for name, value in list(vars(holder).items()):
        if isinstance(value, np.ndarray):
            setattr(holder, name, np.ascontiguousarray(mine[f"{prefix}{name}"]))
        elif _array_tuple(value):
            setattr(holder, name, type(value)._make(
                np.ascontiguousarray(mine[f"{prefix}{name}/{f}"]) for f in value._fields))


def carried_arrays(state: Particles, stepper: Any) -> dict[str, np.ndarray]:
    """Every evolving array of a run, by name ("particles/x", "stepper/a",
    "stepper/rows/cand", ...); the arrays themselves, not copies."""
    out = {f"particles/{name}": getattr(state, name) for name in PARTICLE_FIELDS}
    out.update(held_arrays(stepper, "stepper/"))
    return out


def put_back(state: Particles, stepper: Any, arrays: dict[str, np.ndarray]) -> None:
    """Replace a fresh run's arrays by saved ones; a saved set of other names or dtypes (a
    Stepper that changed) is a ValueError naming the first difference."""
    for name in PARTICLE_FIELDS:
        if f"particles/{name}" not in arrays:
            raise ValueError(f"the saved arrays have no 'particles/{name}'")
    put_held_arrays(stepper, arrays, "stepper/")
    for name in PARTICLE_FIELDS:
        setattr(state, name, np.ascontiguousarray(arrays[f"particles/{name}"]))
