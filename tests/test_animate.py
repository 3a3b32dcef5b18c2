"""Tests of sphcore.present.animate and its workflow script: frame counts, times and pixel sizes
of the GIF and the strip, colours fixed per particle, atomic writes; facts, not pixels."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from sphcore.cavity.case import run_case
from sphcore.files.runs import read_run
from sphcore.params import CaseSpec
from sphcore.present import animate as An
from sphcore.schemes.paper.params import PaperParams
from sphcore.schemes.tvf.params import TVFParams

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "workflow" / "scripts"


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Real run files of 10² particles, 60 steps, snapshots every 20: paper and TVF schemes."""
    folder = tmp_path_factory.mktemp("runs")
    out = {"paper": folder / "paper.h5", "tvf": folder / "tvf.h5"}
    run_case(CaseSpec("random", 10), PaperParams(steps=60), out["paper"], snapshot_every=20,
             progress=False)
    run_case(CaseSpec("random", 10), TVFParams(steps=60), out["tvf"], snapshot_every=20,
             progress=False)
    return out


def gif_frames(path: Path) -> tuple[int, tuple[int, int], int]:
    """Frame count, pixel size and frame duration [ms] of a GIF."""
    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.n_frames, im.size, im.info["duration"]


@pytest.mark.parametrize("scheme", ["paper", "tvf"])
def test_gif_has_one_frame_per_snapshot_plus_the_start(runs, tmp_path, scheme):
    run = read_run(runs[scheme])
    assert len(run.snapshots) == 3
    out = An.animate_run(runs[scheme], tmp_path / "a.gif", fps=5, dpi=50)
    count, size, duration = gif_frames(out)
    assert count == len(run.snapshots) + 1
    assert size == (270, 230)  # the default 5.4 x 4.6 in at 50 dpi
    assert duration == 200  # ms at 5 frames per second


def test_gif_size_is_figsize_times_dpi_even_where_the_product_is_inexact(runs, tmp_path):
    # 4.6 in * 100 dpi = 459.99999999999994 in floating point: still 460 pixels
    out = An.animate_run(runs["paper"], tmp_path / "a.gif", colour_by="speed", dpi=100)
    assert gif_frames(out)[1] == (540, 460)
    out = An.animate_run(runs["paper"], tmp_path / "b.gif", dpi=40, figsize=(4.0, 3.0))
    assert gif_frames(out)[1] == (160, 120)


def test_frame_times_and_steps_are_the_start_then_the_snapshots_in_order(runs):
    run = read_run(runs["paper"])
    frames = An.particle_frames(run)
    assert [f.step for f in frames] == [0, 20, 40, 60]
    dt = run.attrs["dt"]
    assert [f.time for f in frames] == pytest.approx([0.0, 20 * dt, 40 * dt, 60 * dt])
    np.testing.assert_array_equal(frames[0].x, run.initial_x)
    np.testing.assert_array_equal(frames[-1].x, run.snapshots[60]["x"])


def test_row_colours_are_the_initial_row_and_constant_per_particle(runs):
    run = read_run(runs["paper"])
    length, n = run.params["length"], run.attrs["n"]
    frames = An.particle_frames(run, "row")
    expected = np.clip(np.floor(run.initial_x[:, 1] / (length / n)), 0, n - 1)
    for frame in frames:
        np.testing.assert_array_equal(frame.value, expected)
    assert not np.allclose(frames[0].x, frames[-1].x)  # the particles moved, the colours not
    stripes = An.particle_frames(run, "stripes")
    for frame in stripes:  # n = 10 rows in 10 bands: the bands alternate row by row
        np.testing.assert_array_equal(frame.value, expected % 2)


def test_initial_rows_of_a_regular_grid_hold_n_particles_each():
    n, length = 8, 2e-3
    c = (np.arange(n) + 0.5) * length / n
    x0 = np.stack(np.meshgrid(c, c), axis=-1).reshape(-1, 2)
    rows = An.initial_rows(x0, length, n)
    assert np.bincount(rows).tolist() == [n] * n
    np.testing.assert_array_equal(rows, np.floor(x0[:, 1] / (length / n)))
    # positions on or beyond the walls fall in the first and last rows
    edge = An.initial_rows(np.array([[1e-3, -1e-9], [1e-3, 0.0], [1e-3, length]]), length, n)
    assert edge.tolist() == [0, 0, n - 1]


def test_speed_is_the_frame_speed_over_the_lid_speed_on_one_fixed_scale(runs):
    run = read_run(runs["paper"])
    frames = An.particle_frames(run, "speed")
    assert np.all(frames[0].value == 0)  # the fluid starts at rest
    u = run.params["lid_speed"]
    for step, frame in zip([20, 40, 60], frames[1:], strict=True):
        np.testing.assert_allclose(frame.value, np.linalg.norm(run.snapshots[step]["v"],
                                                               axis=1) / u)
    _, norm = An.colour_scale(frames, "speed", run.attrs["n"])
    assert (norm.vmin, norm.vmax) == (0, An.SPEED_MAX)


def test_unknown_colouring_is_refused_naming_the_choices(runs, tmp_path):
    with pytest.raises(ValueError, match="row, stripes, speed"):
        An.animate_run(runs["paper"], tmp_path / "a.gif", colour_by="pressure")
    assert not (tmp_path / "a.gif").exists()


def test_a_failed_write_leaves_no_file_and_no_temporary(runs, tmp_path, monkeypatch):
    out = tmp_path / "a.gif"

    def broken_save(self, fp, *args, **kwargs):
        Path(fp).write_bytes(b"GIF89a half")  # part of a file, then the disk is full
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Image.Image, "save", broken_save)
    with pytest.raises(OSError, match="No space"):
        An.animate_run(runs["paper"], out, dpi=30)
    assert list(tmp_path.iterdir()) == []
    # an earlier animation stays whole when a new one fails
    out.write_bytes(b"earlier")
    with pytest.raises(OSError):
        An.animate_run(runs["paper"], out, dpi=30)
    assert out.read_bytes() == b"earlier"
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]


def test_strip_has_one_row_per_run_and_the_expected_pixel_size(runs, tmp_path):
    out = An.frame_strip([runs["paper"], read_run(runs["tvf"])], tmp_path / "s.png",
                         instants=3, dpi=50, panel=1.0)
    with Image.open(out) as im:
        assert im.format == "PNG"
        # (1.3 + 3 * (1.0 + 0.2) + 1.5) x (0.75 + 2 * (1.0 + 0.4) + 0.15) in at 50 dpi
        assert im.size == (320, 185)
    assert An.pixel_size(An.strip_inches(2, 3, 1.0), 50) == (320, 185)


def test_strip_instants_are_start_middles_and_end():
    assert An.strip_instants(11) == [0, 3, 7, 10]
    assert An.strip_instants(4) == [0, 1, 2, 3]
    assert An.strip_instants(2) == [0, 1]
    assert An.strip_instants(0) == []


def test_a_diverged_run_ends_with_its_kept_last_state(tmp_path):
    path = tmp_path / "div.h5"
    run_case(CaseSpec("random", 10), PaperParams(steps=60, dt=2e-3), path, snapshot_every=10,
             progress=False, on_divergence="record")
    run = read_run(path)
    assert run.attrs["status"] == "diverged" and not run.snapshots
    frames = An.particle_frames(run)
    done = run.attrs["steps_done"]
    assert [f.step for f in frames] == [0, done]
    assert frames[-1].time == pytest.approx(done * run.attrs["dt"])
    np.testing.assert_array_equal(frames[-1].x, run.final["x"])
    assert gif_frames(An.animate_run(path, tmp_path / "div.gif", dpi=30))[0] == 2


def test_the_library_leaves_pyplot_and_the_backend_alone(runs, tmp_path, monkeypatch):
    import matplotlib

    def no_switch(*args, **kwargs):
        raise AssertionError("the library must not choose the backend")

    monkeypatch.setattr(matplotlib, "use", no_switch)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)  # importing it now fails
    out = An.animate_run(runs["paper"], tmp_path / "a.gif", dpi=30)
    An.frame_strip([runs["paper"]], tmp_path / "s.png", instants=2, dpi=20, panel=1.0)
    assert out.exists() and (tmp_path / "s.png").exists()


class _Named(SimpleNamespace):
    """Stand-in for Snakemake's named lists: attributes, items() and indexing."""

    def items(self):
        return vars(self).items()

    def __getitem__(self, i):
        return list(vars(self).values())[i]


def test_workflow_script_writes_the_gif_and_its_log(runs, tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(SCRIPTS))
    sm = SimpleNamespace(
        input=_Named(run=str(runs["tvf"])), output=_Named(gif=str(tmp_path / "tvf.gif")),
        params=_Named(colour_by="stripes", fps=2, dpi=30), log=[str(tmp_path / "a.log")],
        wildcards=_Named(scheme="tvf", case="random_10"))
    runpy.run_path(str(SCRIPTS / "animate.py"), init_globals={"snakemake": sm})
    assert gif_frames(tmp_path / "tvf.gif") == (4, (162, 138), 500)
    assert "tvf.gif" in (tmp_path / "a.log").read_text()


def test_workflow_script_writes_a_strip_of_several_runs(runs, tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(SCRIPTS))
    sm = SimpleNamespace(
        input=_Named(runs=[str(runs["paper"]), str(runs["tvf"])]),
        output=_Named(strip=str(tmp_path / "strip.png")),
        params=_Named(colour_by="speed", instants=2, strip_dpi=20),
        log=[str(tmp_path / "s.log")], wildcards=_Named(scheme="paper"))
    runpy.run_path(str(SCRIPTS / "animate.py"), init_globals={"snakemake": sm})
    with Image.open(tmp_path / "strip.png") as im:
        assert im.size == (116, 86)  # (1.3 + 2 * 1.5 + 1.5) x (0.75 + 2 * 1.7 + 0.15) in
