"""HDF5 run files (format "sphcore-run/1"), atomic writes, output checks and provenance.

Layout (all arrays SI, float64; N = fluid particles, W = wall particles):
  /                 attributes: format, case_id, distribution, n, seed, jitter, scheme, dt, steps,
                    steps_done, params (JSON), sphcore_version, source_hash, python_version,
                    numpy_version, numba_version, h5py_version, cpu, wall_seconds,
                    particle_steps_per_second, status ("complete" | "diverged"), message,
                    timestep_limits (JSON, s), created (UTC ISO time), extra attributes
  initial/x, initial/v       (N, 2) m, m/s
  walls/x, walls/v           (W, 2) m, m/s (lid row first)
  final/x, final/v           (N, 2): x^s and the reported v^{s-1/2} (XSPH included)
  final/rho, final/p, final/e  (N,) of the last evaluation; e is v-level specific energy
  snapshots/<step:06d>/{x,v,rho,p}   attribute step, time
  history/<quantity>         1-D, attribute unit and description
The file is written under a temporary name and renamed when complete, so a file at the final
path is always whole; its ``status`` says whether the run itself completed. Arrays of more than
a few elements carry HDF5's fletcher32 checksum, verified on every read, so damaged bytes are an
error naming the file, not numbers to analyse.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import platform
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from sphcore import __version__
from sphcore.records import HISTORY_FIELDS as HISTORY_META
from sphcore.sources import SOLVER_MODULES, source_hash

FORMAT = "sphcore-run/1"
CHECKSUM_MIN_SIZE = 16  # datasets with at least this many elements carry a fletcher32 checksum


class DamagedFile(ValueError):
    """A project file that exists but cannot be read whole (truncated, garbled, not HDF5)."""


def cpu_model() -> str:
    """The CPU's model name (the compiled loops' form depends on it), as Linux reports it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def provenance() -> dict[str, str]:
    """Package version, source hashes (all of sphcore, solver only), creation time, the
    versions of Python and of the libraries that shape the numbers, and the CPU model (read
    from package metadata: no import of Numba)."""
    from importlib.metadata import version

    return {
        "sphcore_version": __version__,
        "source_hash": source_hash(),
        "solver_hash": source_hash(SOLVER_MODULES),
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "python_version": platform.python_version(),
        **{f"{name}_version": version(name) for name in ("numpy", "numba", "h5py")},
        "cpu": cpu_model(),
    }


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path: str | Path) -> list[Path]:
    """Delete the temporary siblings ``.{name}.tmp-PID`` of ``path`` whose writer is no longer
    running (a killed write); returns what was removed."""
    path = Path(path)
    removed = []
    for tmp in path.parent.glob(f".{path.name}.tmp-*"):
        pid = tmp.name.rsplit("-", 1)[-1]
        if pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)):
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed


def prepare_output(path: str | Path, also_remove: list[Path] | None = None) -> Path:
    """Check before any long computation that ``path`` can be written (not a directory, its
    folder creatable and writable), and clear what an earlier attempt left there: stale
    temporaries and the files in ``also_remove`` (e.g. run.diverged.h5)."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"output {path} is a directory; give a file name such as "
                         f"{path / 'run.h5'}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        probe = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        probe.touch()
        probe.unlink()
    except OSError as err:
        raise ValueError(f"output {path} cannot be written ({err.strerror}); choose a "
                         "writable folder") from None
    remove_stale_temporaries(path)
    for old in also_remove or []:
        if Path(old).exists():
            Path(old).unlink()
    return path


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


def quarantine(path: str | Path) -> Path:
    """Rename a damaged file to ``{stem}.damaged{suffix}`` beside it (replacing an older one)
    so that the step that makes it runs again; returns the new path."""
    path = Path(path)
    aside = path.with_name(f"{path.stem}.damaged{path.suffix}")
    os.replace(path, aside)
    return aside


def put(group: h5py.Group, name: str, arr: Any) -> h5py.Dataset:
    """Create dataset ``name``; arrays of CHECKSUM_MIN_SIZE elements or more get fletcher32."""
    arr = np.asarray(arr)
    if arr.size >= CHECKSUM_MIN_SIZE:
        return group.create_dataset(name, data=arr, fletcher32=True, chunks=True)
    return group.create_dataset(name, data=arr)


def write_run(path: str | Path, data: RunData) -> None:
    """Write ``data`` to ``path`` atomically (temporary name, then rename)."""
    with atomic_output(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        for key, value in data.attrs.items():
            f.attrs[key] = _attr(value)
        put(f, "initial/x", data.initial_x)
        put(f, "initial/v", data.initial_v)
        put(f, "walls/x", data.walls_x)
        put(f, "walls/v", data.walls_v)
        for key, arr in data.final.items():
            put(f, f"final/{key}", arr)
        snaps = f.create_group("snapshots")
        for step, arrays in sorted(data.snapshots.items()):
            g = snaps.create_group(f"{step:06d}")
            g.attrs["step"] = step
            if "time" in arrays:
                g.attrs["time"] = float(arrays["time"])
            for key, arr in arrays.items():
                if key != "time":
                    put(g, key, arr)
        hist = f.create_group("history")
        for key, arr in data.history.items():
            put(hist, key, arr)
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
    if path.is_dir():
        raise ValueError(f"{path} is a directory, not a {kind} file ({fmt})")
    if not h5py.is_hdf5(path):
        raise DamagedFile(f"{path} is not a readable HDF5 {kind} file (truncated, damaged or "
                          f"another kind of file); rerun the {step} step that makes it, e.g. "
                          f"snakemake -R {step} {path}")
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise DamagedFile(f"{path} cannot be opened as HDF5 ({err}); rerun the {step} step "
                          "that makes it") from None
    with f:
        if f.attrs.get("format") != fmt:
            raise ValueError(f"{path} is not a {fmt} file (format = {f.attrs.get('format')!r})")
        attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in f.attrs.items()}
        try:
            yield f, attrs
        except (OSError, KeyError) as err:
            raise DamagedFile(f"{path} is damaged ({err}); rerun the {step} step that makes "
                              f"it, e.g. snakemake -R {step} {path}") from None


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



def read_run_or_quarantine(path: str | Path, snapshots: bool = True) -> RunData:
    """``read_run``; a damaged file is moved aside (``quarantine``) so that the step that
    makes it is planned again, and the error says so."""
    try:
        return read_run(path, snapshots=snapshots)
    except DamagedFile as err:
        aside = quarantine(path)
        raise DamagedFile(f"{err}. Moved it to {aside}; `snakemake -j2 all` makes it "
                          "again.") from None
