"""HDF5 run files (format "sphcore-run/1") and provenance.

Layout (all arrays SI, float64; N = fluid particles, W = wall particles):
  /                 attributes: format, case_id, distribution, n, seed, jitter, scheme, dt, steps,
                    steps_done, params (JSON), sphcore_version, source_hash, wall_seconds,
                    particle_steps_per_second, status ("complete" | "diverged"), message,
                    timestep_limits (JSON, s), created (UTC ISO time), extra attributes
  initial/x, initial/v       (N, 2) m, m/s
  walls/x, walls/v           (W, 2) m, m/s (lid row first)
  final/x, final/v           (N, 2): x^s and the reported v^{s-1/2} (XSPH included)
  final/rho, final/p, final/e  (N,) of the last evaluation; e is v-level specific energy
  snapshots/<step:06d>/{x,v,rho,p}   attribute step, time
  history/<quantity>         1-D, attribute unit and description
The file is written under a temporary name and renamed when complete, so a file at the final
path is always whole; its ``status`` says whether the run itself completed.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from . import __version__
from .integrate import HISTORY_FIELDS as HISTORY_META
from .sources import SOLVER_MODULES, source_hash

FORMAT = "sphcore-run/1"


__all__ = ["SOLVER_MODULES", "RunData", "atomic_output", "open_checked", "provenance", "read_run",
           "source_hash", "write_atomically", "write_run"]


def provenance() -> dict[str, str]:
    """Package version, source hashes (all of sphcore, solver only) and creation time."""
    return {
        "sphcore_version": __version__,
        "source_hash": source_hash(),
        "solver_hash": source_hash(SOLVER_MODULES),
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }


@contextlib.contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """Yield a temporary sibling of ``path`` to write; rename it to ``path`` when the block
    completes, delete it when the block fails, so a file at ``path`` is always whole."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_atomically(path: str | Path, write: Callable[[Path], Any]) -> None:
    """``write(tmp)`` to a temporary sibling of ``path``, then rename (see atomic_output)."""
    with atomic_output(path) as tmp:
        write(tmp)


def _attr(value: Any) -> Any:
    if isinstance(value, dict | list | tuple):
        return json.dumps(value, sort_keys=True)
    if value is None:
        return "null"
    return value


@dataclass
class RunData:
    """A run file in memory (see the module docstring for the meaning of each field)."""

    attrs: dict[str, Any]
    initial_x: np.ndarray
    initial_v: np.ndarray
    walls_x: np.ndarray
    walls_v: np.ndarray
    final: dict[str, np.ndarray]
    history: dict[str, np.ndarray]
    snapshots: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)

    @property
    def params(self) -> dict[str, Any]:
        return json.loads(self.attrs["params"])

    @property
    def complete(self) -> bool:
        return self.attrs.get("status") == "complete"


def write_run(path: str | Path, data: RunData) -> None:
    """Write ``data`` to ``path`` atomically (temporary name, then rename)."""
    with atomic_output(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        for key, value in data.attrs.items():
            f.attrs[key] = _attr(value)
        f["initial/x"] = data.initial_x
        f["initial/v"] = data.initial_v
        f["walls/x"] = data.walls_x
        f["walls/v"] = data.walls_v
        for key, arr in data.final.items():
            f[f"final/{key}"] = arr
        snaps = f.create_group("snapshots")
        for step, arrays in sorted(data.snapshots.items()):
            g = snaps.create_group(f"{step:06d}")
            g.attrs["step"] = step
            if "time" in arrays:
                g.attrs["time"] = float(arrays["time"])
            for key, arr in arrays.items():
                if key != "time":
                    g[key] = arr
        hist = f.create_group("history")
        for key, arr in data.history.items():
            hist[key] = arr
            unit, desc = HISTORY_META.get(key, ("", ""))
            hist[key].attrs["unit"] = unit
            hist[key].attrs["description"] = desc


@contextlib.contextmanager
def open_checked(path: str | Path, fmt: str, kind: str,
                 step: str) -> Iterator[tuple[h5py.File, dict[str, Any]]]:
    """Open an HDF5 output of this project for reading, with its root attributes as Python
    values; a missing file or another format is one clear error naming the file and the step
    that makes it."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{kind} file {path} does not exist; run the {step} step first")
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != fmt:
            raise ValueError(f"{path} is not a {fmt} file (format = {f.attrs.get('format')!r})")
        yield f, {k: (v.item() if isinstance(v, np.generic) else v) for k, v in f.attrs.items()}


def read_run(path: str | Path, snapshots: bool = True) -> RunData:
    """Read a run file; raises ValueError naming the file when it is not a sphcore run."""
    with open_checked(path, FORMAT, "run", "simulate") as (f, attrs):
        snaps = {}
        if snapshots:
            for name, g in f["snapshots"].items():
                snaps[int(name)] = {k: g[k][()] for k in g}
                snaps[int(name)]["time"] = g.attrs.get("time", np.nan)
        return RunData(
            attrs=attrs,
            initial_x=f["initial/x"][()],
            initial_v=f["initial/v"][()],
            walls_x=f["walls/x"][()],
            walls_v=f["walls/v"][()],
            final={k: f["final"][k][()] for k in f["final"]},
            history={k: f["history"][k][()] for k in f["history"]},
            snapshots=snaps,
        )

