"""Checkpoint files (format "sphcore-checkpoint/1"): a run's carried state, written as it goes
so that a killed run continues where it stopped, with the bits of an uninterrupted run.

A checkpoint lives beside its run file as ``{stem}.checkpoint.h5`` and is removed once the run
file is written. It is written under a temporary name and renamed, so a kill during a write
leaves the previous checkpoint whole; its arrays carry HDF5's fletcher32 checksum as a run
file's do (files.runs.put).

Layout: root attributes format, identity (JSON: what the run is), identity_hash, done (steps),
wall_seconds [s]; arrays/<name> (solver.resume.carried_arrays); history (done, fields) as the
loop holds it; snapshots/<step:06d>/<field>.

A checkpoint is used only when its identity matches the run's: the stage, case, scheme,
parameters, step count, snapshot and history spacing, stopping rule, initial particles and
solver sources. Otherwise, or when it is damaged, truncated or of a newer format, the run
starts afresh and the log says why in one sentence. A failed write (no space left, for one)
leaves the previous checkpoint valid and the run goes on; the log says so once.
"""

from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from sphcore.files.runs import atomic_output, put, remove_stale_temporaries
from sphcore.solver.resume import Saved
from sphcore.sources import SOLVER_MODULES, source_hash

log = logging.getLogger("sphcore")

FORMAT = "sphcore-checkpoint/1"
FORMAT_VERSION = 1


def checkpoint_path(out: str | Path) -> Path:
    """Where the checkpoint of the run file ``out`` lives (``run.h5`` -> ``run.checkpoint.h5``)."""
    out = Path(out)
    return out.with_name(f"{out.stem}.checkpoint{out.suffix}")


def initial_hash(*arrays: np.ndarray) -> str:
    """sha256 of the initial particles' arrays (their bytes and shapes), 16 hex digits."""
    digest = hashlib.sha256()
    for arr in arrays:
        arr = np.ascontiguousarray(arr)
        digest.update(f"{arr.dtype}{arr.shape}".encode())
        digest.update(arr.tobytes())
    return digest.hexdigest()[:16]


def _differing_key(saved: dict[str, Any], wanted: dict[str, Any]) -> str:
    keys = sorted(set(saved) | set(wanted))
    return next((k for k in keys if saved.get(k) != wanted.get(k)), "identity")


class CheckpointFile:
    """The checkpoint of one run: saved every ``every`` steps to ``path``; loaded only when
    ``resume`` is set and its identity equals ``identity`` (JSON-able: what the run is)."""

    def __init__(self, path: str | Path, every: int, identity: dict[str, Any],
                 resume: bool = True, label: str = "run") -> None:
        if not (isinstance(every, int | np.integer) and every >= 1):
            raise ValueError(f"checkpoint_every must be an integer >= 1, got {every!r}")
        self.path = Path(path)
        self.every = int(every)
        self.identity = {**identity, "solver_hash": source_hash(SOLVER_MODULES)}
        self.text = json.dumps(self.identity, sort_keys=True, default=str)
        self.resume = resume
        self.label = label
        self.failed_write = False
        remove_stale_temporaries(self.path)  # a write that a kill interrupted

    def load(self) -> Saved | None:
        """The saved state, or None (no checkpoint, not resuming, or not usable: logged)."""
        if not self.path.exists():
            return None
        if not self.resume:
            log.info("%s: starting afresh without resume; the checkpoint %s will be replaced",
                     self.label, self.path)
            return None
        try:
            return self._read()
        except _Unusable as why:
            log.warning("%s: starting afresh: the checkpoint %s %s", self.label, self.path, why)
            return None

    def _read(self) -> Saved:
        if not h5py.is_hdf5(self.path):
            raise _Unusable("is damaged or truncated (not readable as HDF5)")
        try:
            with h5py.File(self.path, "r") as f:
                fmt = str(f.attrs.get("format", ""))
                if not fmt.startswith("sphcore-checkpoint/"):
                    raise _Unusable(f"is not a checkpoint (format {fmt!r})")
                version = fmt.rsplit("/", 1)[-1]
                if not version.isdigit() or int(version) > FORMAT_VERSION:
                    raise _Unusable(f"was written by a newer sphcore (format {fmt!r}; this one "
                                    f"reads {FORMAT!r})")
                saved = json.loads(str(f.attrs["identity"]))
                if saved != json.loads(self.text):
                    key = _differing_key(saved, json.loads(self.text))
                    raise _Unusable(f"belongs to another run: its {key} differs")
                arrays = {f"{group}/{name}": ds[()] for group, name, ds in _datasets(f["arrays"])}
                history = f["history"][()]
                snaps = [(int(g.attrs["step"]), {k: g[k][()] for k in g})
                         for _, g in sorted(f["snapshots"].items())]
                return Saved(int(f.attrs["done"]), arrays, history, snaps,
                             float(f.attrs["wall_seconds"]))
        except _Unusable:
            raise
        except (OSError, KeyError, ValueError) as err:
            raise _Unusable(f"is damaged or truncated ({err})") from None

    def save(self, saved: Saved) -> None:
        """Write ``saved`` atomically; a failed write keeps the previous checkpoint and the run
        goes on (logged the first time)."""
        try:
            with atomic_output(self.path) as tmp, h5py.File(tmp, "w") as f:
                f.attrs["format"] = FORMAT
                f.attrs["identity"] = self.text
                f.attrs["done"] = saved.done
                f.attrs["wall_seconds"] = saved.wall_seconds
                for name, arr in saved.arrays.items():
                    put(f, f"arrays/{name}", arr)
                put(f, "history", saved.history)
                snaps = f.create_group("snapshots")
                for step, fields in saved.snapshots:
                    g = snaps.create_group(f"{step:06d}")
                    g.attrs["step"] = step
                    for key, arr in fields.items():
                        put(g, key, arr)
        except OSError as err:
            if not self.failed_write:
                log.warning("%s: could not write the checkpoint %s (%s); the previous one "
                            "stays valid and the run goes on", self.label, self.path,
                            err.strerror or err)
            self.failed_write = True

    def remove(self) -> None:
        """Delete the checkpoint (the run file is written)."""
        self.path.unlink(missing_ok=True)


class _Unusable(Exception):
    """Why a checkpoint cannot continue this run (the rest of a sentence)."""


def _datasets(group: h5py.Group, prefix: str = ""):
    """(group path, name, dataset) of every dataset below ``group``, paths relative to it."""
    for name, item in group.items():
        if isinstance(item, h5py.Dataset):
            head, _, tail = f"{prefix}{name}".rpartition("/")
            yield head, tail, item
        else:
            yield from _datasets(item, f"{prefix}{name}/")
