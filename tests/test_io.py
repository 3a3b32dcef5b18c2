"""Atomic outputs: a file at its final path is always whole."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from sphcore.files.runs import (
    FORMAT,
    DamagedFile,
    RunData,
    atomic_output,
    read_run,
    write_atomically,
    write_run,
)


def test_failed_write_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out" / "stokes.h5"

    def failing(tmp: Path) -> None:
        tmp.write_text("half")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        write_atomically(target, failing)
    assert list((tmp_path / "out").iterdir()) == []


def test_completed_write_replaces_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "table.csv"
    target.write_text("old")
    with atomic_output(target) as tmp:
        assert tmp.parent == target.parent and tmp != target
        tmp.write_text("new")
        assert target.read_text() == "old"  # untouched until the block completes
    assert target.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]


# --- run files: write/read round trip and damage detection -----------------------------------


def known_run() -> RunData:
    """A RunData whose every array is distinct and known (N = 16 fluid, W = 8 walls)."""
    rng = np.random.default_rng(42)
    n, w, steps = 16, 8, 20
    attrs = {"case_id": "random_4", "distribution": "random", "n": 4, "seed": 7, "dt": 1e-5,
             "steps": steps, "steps_done": steps, "relaxed": True, "status": "complete",
             "params": {"xsph_eps": 0.3, "list": [1, 2, 3]}, "timestep_limits": {"viscous": 2.0},
             "note": None, "wall_seconds": 0.25}
    final = {k: rng.normal(size=shape) for k, shape in
             (("x", (n, 2)), ("v", (n, 2)), ("rho", (n,)), ("p", (n,)), ("e", (n,)))}
    history = {"time": np.arange(1, steps + 1) * 1e-5, "kinetic_energy": rng.random(steps),
               "min_distance": rng.random(steps), "custom": np.arange(steps, dtype=float)}
    snapshots = {step: {"x": rng.normal(size=(n, 2)), "v": rng.normal(size=(n, 2)),
                        "rho": rng.random(n), "p": rng.random(n), "time": step * 1e-5}
                 for step in (10, 20)}
    return RunData(attrs, rng.normal(size=(n, 2)), np.zeros((n, 2)), rng.normal(size=(w, 2)),
                   rng.normal(size=(w, 2)), final, history, snapshots)


def test_run_file_round_trip(tmp_path: Path) -> None:
    data = known_run()
    path = tmp_path / "run.h5"
    write_run(path, data)
    back = read_run(path)
    for name in ("initial_x", "initial_v", "walls_x", "walls_v"):
        np.testing.assert_array_equal(getattr(back, name), getattr(data, name), err_msg=name)
    assert sorted(back.final) == sorted(data.final)
    for key, arr in data.final.items():
        np.testing.assert_array_equal(back.final[key], arr, err_msg=key)
    assert sorted(back.history) == sorted(data.history)
    for key, arr in data.history.items():
        np.testing.assert_array_equal(back.history[key], arr, err_msg=key)
    assert sorted(back.snapshots) == [10, 20]
    for step, arrays in data.snapshots.items():
        assert back.snapshots[step]["time"] == arrays["time"]
        for key in ("x", "v", "rho", "p"):
            np.testing.assert_array_equal(back.snapshots[step][key], arrays[key])
    # attributes: scalars as they were, containers as sorted JSON, None as "null"
    assert back.attrs["format"] == FORMAT == "sphcore-run/1"
    for key in ("case_id", "distribution", "n", "seed", "dt", "steps", "steps_done", "status",
                "wall_seconds"):
        assert back.attrs[key] == data.attrs[key], key
        assert type(back.attrs[key]) is type(data.attrs[key]), key
    assert back.attrs["relaxed"] is True or back.attrs["relaxed"] == 1
    assert back.params == data.attrs["params"]
    assert json.loads(back.attrs["timestep_limits"]) == {"viscous": 2.0}
    assert back.attrs["note"] == "null"
    assert back.complete
    with h5py.File(path, "r") as f:
        # history units and descriptions (README: time [s], kinetic energy [J/m], ...)
        assert f["history/time"].attrs["unit"] == "s"
        assert f["history/kinetic_energy"].attrs["unit"] == "J/m"
        assert f["history/min_distance"].attrs["unit"] == "m"
        assert f["history/kinetic_energy"].attrs["description"]
        assert f["history/custom"].attrs["unit"] == ""  # a quantity the vocabulary lacks
        assert f["snapshots/000010"].attrs["step"] == 10
        # arrays of 16 elements or more carry a checksum
        assert f["initial/x"].fletcher32 and f["history/time"].fletcher32
    # snapshots=False skips them
    assert read_run(path, snapshots=False).snapshots == {}


def _garble(path: Path, dataset: str) -> None:
    """Overwrite 8 bytes inside ``dataset``'s stored data in place (file size unchanged)."""
    with h5py.File(path, "r") as f:
        dset = f[dataset]
        if dset.chunks is None:
            offset = dset.id.get_offset()
        else:
            offset = dset.id.get_chunk_info(0).byte_offset
        assert offset is not None
    size = path.stat().st_size
    with path.open("r+b") as fh:
        fh.seek(offset + 16)
        old = fh.read(8)
        fh.seek(offset + 16)
        fh.write(bytes(b ^ 0xFF for b in old))
    assert path.stat().st_size == size


@pytest.mark.parametrize("dataset", ["initial/x", "final/v", "history/kinetic_energy",
                                     "snapshots/000020/x"])
def test_garbled_bytes_are_an_error_naming_the_file(tmp_path: Path, dataset: str) -> None:
    path = tmp_path / "run.h5"
    write_run(path, known_run())
    _garble(path, dataset)
    with pytest.raises(DamagedFile, match=str(path)):
        read_run(path)


def test_truncated_file_is_an_error_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / "run.h5"
    write_run(path, known_run())
    size = path.stat().st_size
    for keep in (size // 2, size - 64):
        cut = tmp_path / f"cut_{keep}.h5"
        cut.write_bytes(path.read_bytes()[:keep])
        with pytest.raises(DamagedFile, match=str(cut)):
            read_run(cut)
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"\x00" * 4096)
    with pytest.raises(DamagedFile, match=str(junk)):
        read_run(junk)


def test_a_run_file_records_the_library_versions_and_the_cpu(tmp_path) -> None:
    from importlib.metadata import version

    from sphcore.cavity.case import write_initial
    from sphcore.files.runs import read_run
    from sphcore.params import CaseSpec
    from sphcore.schemes.paper.params import PaperParams

    write_initial(CaseSpec("regular", 6), PaperParams(), tmp_path / "i.h5")
    attrs = read_run(tmp_path / "i.h5").attrs
    for name in ("numpy", "numba", "h5py"):
        assert attrs[f"{name}_version"] == version(name)
    assert attrs["python_version"].startswith("3.11")
    assert attrs["cpu"] and attrs["cpu"] != "unknown"
