"""The ParaView view of a run file (run.xdmf + run.xdmf.h5): read back through meshio's XDMF
reader it gives the run file's arrays bit for bit at the snapshot times, as 3-D points and
3-component vectors with a zero z, the speed |v|, and the walls beside the fluid at every
time; it moves with the run and never leaves a half-written file."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import meshio
import numpy as np
import pytest

import sphcore.files.xdmf as xdmf_module
from sphcore.cavity.case import run_case
from sphcore.files.xdmf import companion_path, write_xdmf
from sphcore.params import CaseSpec
from sphcore.schemes.paper.params import PaperParams

LID_SPEED = PaperParams().lid_speed
Grid = tuple[np.ndarray, dict[str, np.ndarray]]  # points, point data
Step = tuple[float, dict[str, Grid]]  # time, grid name -> grid


@pytest.fixture(scope="module")
def snapshot_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real run: random 10 x 10, 40 steps, snapshots at steps 10, 20, 30, 40."""
    out = tmp_path_factory.mktemp("snapshots") / "run.h5"
    run_case(CaseSpec("random", 10), PaperParams(steps=40), out, snapshot_every=10,
             progress=False)
    return out


@pytest.fixture
def run_file(snapshot_run: Path, tmp_path: Path) -> Path:
    """This test's own copy of the run, alone in its folder (tests move or extend it)."""
    path = tmp_path / "run.h5"
    shutil.copyfile(snapshot_run, path)
    return path


def read_steps(xdmf: Path) -> list[Step]:
    """(time, {grid name: (points, point data)}) of every step, as meshio reads them.

    meshio reads one uniform grid per file (``meshio.read``) and its TimeSeriesReader assumes
    one fixed mesh, while every step here is a spatial collection of moving grids. So each
    uniform grid is copied alone into a one-grid XDMF file beside ``xdmf`` (its HDF5 paths
    then resolve as in the original) and read with ``meshio.read``; the time comes from the
    step's <Time>."""
    root = ET.parse(xdmf).getroot()
    (temporal,) = root.findall("./Domain/Grid")
    assert temporal.get("CollectionType") == "Temporal"
    one = xdmf.with_name("one-grid.xdmf")
    steps = []
    for spatial in temporal:
        assert spatial.get("CollectionType") == "Spatial"
        grids = {}
        for grid in spatial.findall("Grid"):
            document = ET.Element("Xdmf", Version="3.0")
            ET.SubElement(document, "Domain").append(grid)
            ET.ElementTree(document).write(one)
            mesh = meshio.read(one)
            one.unlink()
            assert [c.type for c in mesh.cells] == ["vertex"]
            assert np.array_equal(mesh.cells[0].data.ravel(), np.arange(len(mesh.points)))
            grids[grid.get("Name")] = (mesh.points, mesh.point_data)
        steps.append((float(spatial.find("Time").get("Value")), grids))
    return steps


def snapshot_groups(f: h5py.File) -> list[h5py.Group]:
    return sorted(f["snapshots"].values(), key=lambda g: int(g.attrs["step"]))


def planar(a: np.ndarray) -> np.ndarray:
    """A (n, 3) point or vector array as (n, 2), after checking its z column is all zero."""
    assert a.ndim == 2 and a.shape[1] == 3
    assert np.all(a[:, 2] == 0)
    return a[:, :2]


def assert_speed(speed: np.ndarray, v: np.ndarray) -> None:
    """``speed`` is |v| of the (n, 2) velocities ``v`` to rounding."""
    np.testing.assert_allclose(speed, np.linalg.norm(v, axis=1), rtol=1e-15, atol=0)


def assert_same_steps(a: list[Step], b: list[Step]) -> None:
    assert len(a) == len(b)
    for (ta, ga), (tb, gb) in zip(a, b, strict=True):
        assert ta == tb and sorted(ga) == sorted(gb)
        for name in ga:
            (pa, da), (pb, db) = ga[name], gb[name]
            assert np.array_equal(pa, pb) and sorted(da) == sorted(db)
            assert all(np.array_equal(da[k], db[k]) for k in da)


def assert_walls(grid: Grid, f: h5py.File) -> None:
    """The wall grid: the run file's wall particles, their velocity and speed; only the lid
    row moves, at the lid speed."""
    points, data = grid
    assert sorted(data) == ["speed", "velocity"]
    assert np.array_equal(planar(points), f["walls/x"][()])
    assert np.array_equal(planar(data["velocity"]), f["walls/v"][()])
    assert_speed(data["speed"], f["walls/v"][()])
    assert set(np.unique(data["speed"])) == {0.0, LID_SPEED}


def test_every_snapshot_reads_back_exactly_at_its_time(run_file: Path) -> None:
    xdmf = write_xdmf(run_file)
    assert xdmf == run_file.parent / "run.xdmf"
    assert companion_path(xdmf) == run_file.parent / "run.xdmf.h5"
    steps = read_steps(xdmf)
    with h5py.File(run_file) as f:
        groups = snapshot_groups(f)
        assert [int(g.attrs["step"]) for g in groups] == [10, 20, 30, 40]
        assert len(steps) == len(groups)
        for (t, grids), g in zip(steps, groups, strict=True):
            assert t == g.attrs["time"]
            assert sorted(grids) == ["fluid", "walls"]
            points, data = grids["fluid"]
            assert np.array_equal(planar(points), g["x"][()])
            assert sorted(data) == ["density", "pressure", "speed", "velocity"]
            assert np.array_equal(planar(data["velocity"]), g["v"][()])
            assert_speed(data["speed"], g["v"][()])
            assert np.array_equal(data["density"], g["rho"][()])
            assert np.array_equal(data["pressure"], g["p"][()])
            assert_walls(grids["walls"], f)


def test_one_temporal_collection_of_fluid_and_walls_every_item_in_hdf5(run_file: Path) -> None:
    xdmf = write_xdmf(run_file)
    root = ET.parse(xdmf).getroot()
    (temporal,) = root.findall("./Domain/Grid")
    assert (temporal.get("GridType"), temporal.get("CollectionType")) == ("Collection",
                                                                          "Temporal")
    times = []
    for step in temporal:
        assert step.get("CollectionType") == "Spatial"
        times.append(float(step.find("Time").get("Value")))
        assert [g.get("Name") for g in step.findall("Grid")] == ["fluid", "walls"]
        for grid in step.findall("Grid"):
            assert grid.find("Geometry").get("GeometryType") == "XYZ"
            assert grid.find("Topology").get("TopologyType") == "Polyvertex"
            vectors = [a for a in grid.findall("Attribute") if a.get("AttributeType") == "Vector"]
            assert vectors and all(a.find("DataItem").get("Dimensions").endswith(" 3")
                                   for a in vectors)
    assert times == sorted(times) and len(set(times)) == len(times) == 4

    files = {"run.h5": h5py.File(run_file), "run.xdmf.h5": h5py.File(companion_path(xdmf))}
    with files["run.h5"], files["run.xdmf.h5"]:
        for item in root.iter("DataItem"):
            # no inline numbers: every item is a dataset of one of the two files, its shape
            assert item.get("Format") == "HDF"
            name, dataset = item.text.split(":")
            assert item.get("Dimensions") == " ".join(map(str, files[name][dataset].shape))
        # the companion holds what the run file lacks in that form, not density or pressure
        stored = []
        files["run.xdmf.h5"].visit(stored.append)
        assert not [s for s in stored if s.endswith(("rho", "p", "density", "pressure"))]


def test_the_run_file_is_only_read(run_file: Path) -> None:
    before = run_file.read_bytes()
    write_xdmf(run_file)
    assert run_file.read_bytes() == before


def test_view_moved_with_the_run_still_reads(run_file: Path, tmp_path: Path) -> None:
    xdmf = write_xdmf(run_file)
    expected = read_steps(xdmf)
    moved = tmp_path / "archive" / "case"
    moved.mkdir(parents=True)
    for path in (run_file, xdmf, companion_path(xdmf)):
        shutil.move(path, moved / path.name)
    assert list(run_file.parent.glob("run*")) == []
    assert_same_steps(read_steps(moved / "run.xdmf"), expected)


def test_view_in_another_folder_points_back_by_a_relative_path(run_file: Path,
                                                               tmp_path: Path) -> None:
    out = tmp_path / "views" / "case.xdmf"
    assert write_xdmf(run_file, out) == out
    assert companion_path(out) == tmp_path / "views" / "case.xdmf.h5"
    refs = {item.text.split(":")[0] for item in ET.parse(out).iter("DataItem")}
    assert refs == {"../run.h5", "case.xdmf.h5"}
    assert_same_steps(read_steps(out), read_steps(write_xdmf(run_file)))


@pytest.mark.parametrize("failing", ["companion", "xdmf"])
def test_a_failed_write_leaves_the_earlier_view_whole(run_file: Path, failing: str,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    xdmf = write_xdmf(run_file)
    folder = run_file.parent
    names = ["run.h5", "run.xdmf", "run.xdmf.h5"]
    assert sorted(p.name for p in folder.iterdir()) == names  # no temporaries left
    expected = read_steps(xdmf)
    before = xdmf.read_bytes()

    def companion_half_then_fail(f: h5py.File, states: list, tmp: Path) -> None:
        with h5py.File(tmp, "w") as out:
            out["fluid/connectivity"] = np.arange(3)
        raise OSError("No space left on device")

    def xml_half_then_fail(self: ET.ElementTree, file: str | Path, *args, **kwargs) -> None:
        Path(file).write_bytes(b"<?xml version='1.0' encoding='utf-8'?>\n<Xdmf Version=")
        raise OSError("No space left on device")

    if failing == "companion":
        monkeypatch.setattr(xdmf_module, "_write_companion", companion_half_then_fail)
    else:
        monkeypatch.setattr(ET.ElementTree, "write", xml_half_then_fail)
    with pytest.raises(OSError, match="No space left"):
        write_xdmf(run_file)
    monkeypatch.undo()
    assert sorted(p.name for p in folder.iterdir()) == names
    assert xdmf.read_bytes() == before
    assert_same_steps(read_steps(xdmf), expected)


def test_run_without_snapshots_shows_the_initial_and_the_final_state(tmp_path: Path) -> None:
    run = tmp_path / "run.h5"
    run_case(CaseSpec("random", 10), PaperParams(steps=10), run, snapshot_every=0,
             progress=False)
    steps = read_steps(write_xdmf(run))
    with h5py.File(run) as f:
        assert len(f["snapshots"]) == 0
        (t0, first), (t1, last) = steps
        assert t0 == 0.0
        assert t1 == int(f.attrs["steps_done"]) * float(f.attrs["dt"]) == 10 * 2e-5
        x0, initial = first["fluid"]
        assert np.array_equal(planar(x0), f["initial/x"][()])
        assert sorted(initial) == ["speed", "velocity"]  # the run file stores no initial rho, p
        assert np.array_equal(planar(initial["velocity"]), f["initial/v"][()])
        x1, final = last["fluid"]
        assert np.array_equal(planar(x1), f["final/x"][()])
        assert sorted(final) == ["density", "pressure", "speed", "velocity"]
        assert np.array_equal(planar(final["velocity"]), f["final/v"][()])
        assert np.array_equal(final["density"], f["final/rho"][()])
        assert np.array_equal(final["pressure"], f["final/p"][()])
        for grids in (first, last):
            assert_walls(grids["walls"], f)


def test_transport_velocity_is_shown_where_the_snapshots_have_it(run_file: Path) -> None:
    # the paper scheme stores none: add one to this copy, as a transport-velocity scheme would
    with h5py.File(run_file, "a") as f:
        for g in snapshot_groups(f):
            g.create_dataset("transport_velocity", data=g["v"][()] * 1.5 + 1e-7,
                             fletcher32=True, chunks=True)
    steps = read_steps(write_xdmf(run_file))
    with h5py.File(run_file) as f:
        for (_, grids), g in zip(steps, snapshot_groups(f), strict=True):
            _, data = grids["fluid"]
            assert sorted(data) == ["density", "pressure", "speed", "transport_velocity",
                                    "velocity"]
            assert np.array_equal(planar(data["transport_velocity"]),
                                  g["transport_velocity"][()])
            assert_speed(data["speed"], g["v"][()])  # the speed is the velocity's


def test_other_files_are_refused_before_anything_is_written(tmp_path: Path) -> None:
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f.attrs["format"] = "something-else/1"
    with pytest.raises(ValueError, match="not a sphcore-run/1 file"):
        write_xdmf(other)
    garbage = tmp_path / "garbage.h5"
    garbage.write_bytes(b"not HDF5 at all")
    with pytest.raises(ValueError, match="not a readable HDF5 run file"):
        write_xdmf(garbage)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["garbage.h5", "other.h5"]
