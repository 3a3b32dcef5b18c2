"""XDMF sidecars of run files: read back through meshio's XDMF reader they give the run file's
arrays bit for bit at the snapshot times; they are small, copy no data and move with the run."""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import meshio
import numpy as np
import pytest
from meshio.xdmf import TimeSeriesReader

from sphcore.cavity.case import run_case
from sphcore.files.xdmf import walls_path, write_xdmf
from sphcore.params import CaseSpec
from sphcore.schemes.paper.params import PaperParams

XINCLUDE = "{http://www.w3.org/2001/XInclude}include"
Step = tuple[float, np.ndarray, dict[str, np.ndarray]]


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
    """(time, points, point data) of every grid of a temporal XDMF file, as meshio reads them.

    meshio's TimeSeriesReader reads the mesh from one grid only (it assumes a fixed mesh); the
    particles move, so it is pointed at each grid in turn and reads that grid's geometry with
    its own parser."""
    steps = []
    with TimeSeriesReader(xdmf) as reader:
        for k in range(reader.num_steps):
            reader.mesh_grid = reader.collection[k]
            points, _ = reader.read_points_cells()
            t, point_data, _ = reader.read_data(k)
            steps.append((t, points, point_data))
    return steps


def snapshot_groups(f: h5py.File) -> list[h5py.Group]:
    return sorted(f["snapshots"].values(), key=lambda g: int(g.attrs["step"]))


def xy(points: np.ndarray) -> np.ndarray:
    """Points as (n, 2); a z column, where a reader adds one, is all zero."""
    assert points.shape[1] in (2, 3)
    assert np.all(points[:, 2:] == 0)
    return points[:, :2]


def assert_same_steps(a: list[Step], b: list[Step]) -> None:
    assert len(a) == len(b)
    for (ta, pa, da), (tb, pb, db) in zip(a, b, strict=True):
        assert ta == tb
        assert np.array_equal(pa, pb)
        assert sorted(da) == sorted(db)
        assert all(np.array_equal(da[k], db[k]) for k in da)


def test_every_snapshot_reads_back_exactly_at_its_time(run_file: Path) -> None:
    xdmf = write_xdmf(run_file)
    assert xdmf == run_file.parent / "run.xdmf"
    steps = read_steps(xdmf)
    with h5py.File(run_file) as f:
        groups = snapshot_groups(f)
        assert [int(g.attrs["step"]) for g in groups] == [10, 20, 30, 40]
        assert len(steps) == len(groups)
        for (t, points, data), g in zip(steps, groups, strict=True):
            assert t == g.attrs["time"]
            assert np.array_equal(xy(points), g["x"][()])
            assert sorted(data) == ["density", "pressure", "velocity"]
            assert np.array_equal(data["velocity"], g["v"][()])
            assert np.array_equal(data["density"], g["rho"][()])
            assert np.array_equal(data["pressure"], g["p"][()])


def test_every_grid_has_one_polyvertex_cell_per_particle(run_file: Path) -> None:
    xdmf = write_xdmf(run_file)
    with h5py.File(run_file) as f:
        n = f["snapshots/000010/x"].shape[0]
    with TimeSeriesReader(xdmf) as reader:
        _, cells = reader.read_points_cells()
    assert [c.type for c in cells] == ["vertex"]
    assert np.array_equal(cells[0].data.ravel(), np.arange(n))

    # the first grid holds the Topology; every later grid includes exactly that element
    root = ET.parse(xdmf).getroot()
    grids = root.findall("./Domain/Grid/Grid")
    topology = grids[0].find("Topology")
    assert topology.get("TopologyType") == "Polyvertex"
    assert topology.get("NumberOfElements") == str(n)
    for grid in grids[1:]:
        assert grid.find("Topology") is None
        (include,) = grid.findall(XINCLUDE)
        xpath = include.get("xpointer").removeprefix("xpointer(").removesuffix(")")
        assert xpath.startswith("/Xdmf/")
        assert root.findall("./" + xpath.removeprefix("/Xdmf/")) == [topology]


def test_wall_sidecar_is_one_static_grid_of_the_wall_particles(run_file: Path) -> None:
    walls = walls_path(write_xdmf(run_file))
    assert walls == run_file.parent / "run.walls.xdmf"
    mesh = meshio.read(walls)
    with h5py.File(run_file) as f:
        assert np.array_equal(xy(mesh.points), f["walls/x"][()])
        assert sorted(mesh.point_data) == ["velocity"]
        assert np.array_equal(mesh.point_data["velocity"], f["walls/v"][()])
        n_walls = f["walls/x"].shape[0]
    assert [(c.type, len(c.data)) for c in mesh.cells] == [("vertex", n_walls)]
    assert ET.parse(walls).getroot().find(".//Time") is None


def test_sidecars_are_small_reference_the_run_file_and_leave_it_untouched(
        run_file: Path) -> None:
    before = run_file.read_bytes()
    xdmf = write_xdmf(run_file)
    assert run_file.read_bytes() == before
    with h5py.File(run_file) as f:
        n_fluid, n_walls = f["snapshots/000010/x"].shape[0], f["walls/x"].shape[0]
        inline_numbers = 0
        for sidecar in (xdmf, walls_path(xdmf)):
            assert sidecar.stat().st_size < 20_000
            root = ET.parse(sidecar).getroot()
            parent = {child: node for node in root.iter() for child in node}
            for element in root.iter():
                text = (element.text or "").strip()
                if element.tag != "DataItem":
                    assert text == "", element.tag
                elif element.get("Format") == "HDF":
                    # a reference into the run file, with the dataset's own shape
                    assert parent[element].tag in ("Geometry", "Attribute")
                    file_name, dataset = text.split(":")
                    assert file_name == "run.h5"
                    assert element.get("Dimensions") == " ".join(map(str, f[dataset].shape))
                else:
                    # the only inline numbers: the connectivity 0 .. n-1 of a Topology
                    assert element.get("Format") == "XML"
                    assert parent[element].tag == "Topology"
                    numbers = np.array(text.split(), dtype=int)
                    assert np.array_equal(numbers, np.arange(len(numbers)))
                    inline_numbers += len(numbers)
    assert inline_numbers == n_fluid + n_walls  # written once per file, not once per step


def test_run_file_and_sidecars_moved_together_still_read(run_file: Path, tmp_path: Path) -> None:
    xdmf = write_xdmf(run_file)
    expected, expected_walls = read_steps(xdmf), meshio.read(walls_path(xdmf))
    moved = tmp_path / "archive" / "case"
    moved.mkdir(parents=True)
    for path in (run_file, xdmf, walls_path(xdmf)):
        shutil.move(path, moved / path.name)
    assert list(run_file.parent.glob("run*")) == []
    assert_same_steps(read_steps(moved / "run.xdmf"), expected)
    walls = meshio.read(moved / "run.walls.xdmf")
    assert np.array_equal(walls.points, expected_walls.points)
    assert np.array_equal(walls.point_data["velocity"], expected_walls.point_data["velocity"])


def test_sidecar_in_another_folder_points_back_by_a_relative_path(run_file: Path,
                                                                  tmp_path: Path) -> None:
    out = tmp_path / "views" / "case.xdmf"
    assert write_xdmf(run_file, out) == out
    assert walls_path(out) == tmp_path / "views" / "case.walls.xdmf"
    for sidecar in (out, walls_path(out)):
        refs = [item.text for item in ET.parse(sidecar).iter("DataItem")
                if item.get("Format") == "HDF"]
        assert refs and all(ref.startswith("../run.h5:/") for ref in refs)
    assert_same_steps(read_steps(out), read_steps(write_xdmf(run_file)))


def test_a_failed_write_leaves_the_earlier_sidecars_whole(run_file: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    xdmf = write_xdmf(run_file)
    folder = run_file.parent
    names = ["run.h5", "run.walls.xdmf", "run.xdmf"]
    assert sorted(p.name for p in folder.iterdir()) == names  # no temporaries left
    before = {p: p.read_bytes() for p in (xdmf, walls_path(xdmf))}

    def write_half_then_fail(self: ET.ElementTree, file: str | Path, *args, **kwargs) -> None:
        Path(file).write_bytes(b"<?xml version='1.0' encoding='utf-8'?>\n<Xdmf Version=")
        raise OSError("No space left on device")

    monkeypatch.setattr(ET.ElementTree, "write", write_half_then_fail)
    with pytest.raises(OSError, match="No space left"):
        write_xdmf(run_file)
    assert {p: p.read_bytes() for p in before} == before
    assert sorted(p.name for p in folder.iterdir()) == names


def test_run_without_snapshots_shows_the_initial_and_the_final_state(tmp_path: Path) -> None:
    run = tmp_path / "run.h5"
    run_case(CaseSpec("random", 10), PaperParams(steps=10), run, snapshot_every=0,
             progress=False)
    steps = read_steps(write_xdmf(run))
    with h5py.File(run) as f:
        assert len(f["snapshots"]) == 0
        (t0, x0, initial), (t1, x1, final) = steps
        assert t0 == 0.0
        assert t1 == int(f.attrs["steps_done"]) * float(f.attrs["dt"]) == 10 * 2e-5
        assert np.array_equal(xy(x0), f["initial/x"][()])
        assert sorted(initial) == ["velocity"]  # the run file stores no initial rho or p
        assert np.array_equal(initial["velocity"], f["initial/v"][()])
        assert np.array_equal(xy(x1), f["final/x"][()])
        assert sorted(final) == ["density", "pressure", "velocity"]
        assert np.array_equal(final["velocity"], f["final/v"][()])
        assert np.array_equal(final["density"], f["final/rho"][()])
        assert np.array_equal(final["pressure"], f["final/p"][()])


def test_transport_velocity_is_shown_where_the_snapshots_have_it(run_file: Path) -> None:
    # the paper scheme stores none: add one to this copy, as a transport-velocity scheme would
    with h5py.File(run_file, "a") as f:
        for g in snapshot_groups(f):
            g.create_dataset("transport_velocity", data=g["v"][()] * 1.5 + 1e-7,
                             fletcher32=True, chunks=True)
    steps = read_steps(write_xdmf(run_file))
    with h5py.File(run_file) as f:
        for (_, _, data), g in zip(steps, snapshot_groups(f), strict=True):
            assert sorted(data) == ["density", "pressure", "transport_velocity", "velocity"]
            assert np.array_equal(data["transport_velocity"], g["transport_velocity"][()])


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
