"""The Snakemake workflow, run for real on copies of the repository's workflow in tmp dirs."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]

TINY = {
    "study": {"distributions": ["regular", "random"], "resolutions": [8, 10], "seeds": [1]},
    "numerics": {"steps": 60, "snapshot_every": 30},
    "relaxation": {"cases": ["random_10"], "min_steps": 10, "max_steps": 100},
    "reference": {"n_cells": 8, "grid_n": 21, "line_n": 101},
    "postprocessing": {"grid_n": 10, "dpi": 60},
}


def deep_update(base: dict, changes: dict) -> dict:
    for key, value in changes.items():
        if isinstance(value, dict):
            deep_update(base.setdefault(key, {}), value)
        else:
            base[key] = value
    return base


def make_workdir(tmp: Path, changes: dict | None = None) -> Path:
    """A copy of the workflow (not the results) with config.yaml changed by ``changes``."""
    for name in ("Snakefile", "workflow", "profiles"):
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, tmp / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy(src, tmp / name)
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    deep_update(config, changes or {})
    (tmp / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    return tmp


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    res = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=workdir,
                         capture_output=True, text=True, timeout=1200)
    if check and res.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{res.stdout}\n{res.stderr}")
    return res


def planned_jobs(workdir: Path, *targets: str) -> dict[str, int]:
    """Rule -> job count of a dry run (the 'Job stats' table)."""
    res = snakemake(workdir, "-n", *targets)
    text = res.stdout + res.stderr
    if "Nothing to be done" in text:
        return {}
    counts = {}
    for line in text.splitlines():
        m = re.match(r"^\s*([A-Za-z_]\w*)\s+(\d+)\s*$", line)
        if m and m.group(1) != "total":
            counts[m.group(1)] = int(m.group(2))
    return counts


EXPECTED_POSTPROCESSING = {"fields", "tables", "figures", "report"}


def test_default_study_plan(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path)
    jobs = planned_jobs(wd, "all")
    assert jobs["simulate"] == 13  # 3 layouts x 4 resolutions + random_60_relaxed
    assert jobs["initial"] == 12
    assert jobs["relax"] == 1
    assert jobs["reference"] == 1
    assert jobs["all"] == 1
    for rule in EXPECTED_POSTPROCESSING & set(jobs):
        assert jobs[rule] == (13 if rule == "fields" else 1), rule


def test_single_case_target_plans_only_that_case(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path)
    assert planned_jobs(wd, "results/runs/random_60/run.h5") == {"initial": 1, "simulate": 1}
    assert planned_jobs(wd, "results/runs/random_60_relaxed/run.h5") == {
        "initial": 1, "relax": 1, "simulate": 1}


@pytest.mark.parametrize(("change", "key"), [
    ({"study": {"distributions": ["regular", "hexagonal"]}}, "study.distributions[1]"),
    ({"study": {"resolutions": [0, 20]}}, "study.resolutions[0]"),
    ({"study": {"jitter": 1.2}}, "study.jitter"),
    ({"numerics": {"dt": 0.0}}, "numerics.dt"),
    ({"numerics": {"stepz": 10}}, "numerics"),
    ({"relaxation": {"cases": ["random_50"]}}, "relaxation.cases[0]"),
])
def test_bad_config_fails_fast_naming_the_key(tmp_path: Path, change: dict, key: str) -> None:
    wd = make_workdir(tmp_path, change)
    res = snakemake(wd, "-n", "all", check=False)
    assert res.returncode != 0
    text = res.stdout + res.stderr
    assert f"config key {key}" in text, text[-2000:]
    assert not (wd / "results").exists()


def test_tiny_study_end_to_end(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, TINY)
    snakemake(wd, "-j2", "all")
    cases = ["regular_8", "regular_10", "random_8", "random_10", "random_10_relaxed"]
    for case in cases:
        with h5py.File(wd / f"results/runs/{case}/run.h5") as f:
            assert f.attrs["status"] == "complete"
            assert f.attrs["steps_done"] == 60
            assert f.attrs["case_id"] == case
    with h5py.File(wd / "results/runs/random_10_relaxed/relax.h5") as f:
        assert f.attrs["stage"] == "relaxation"
    with h5py.File(wd / "results/runs/random_10_relaxed/run.h5") as f, \
            h5py.File(wd / "results/runs/random_10_relaxed/relax.h5") as g:
        # the sheared run starts from the relaxed positions, at rest
        assert (f["initial/x"][()] == g["final/x"][()]).all()
        assert (f["initial/v"][()] == 0).all()
    for name in ("stokes.h5", "centreline_u.csv", "centreline_v.csv", "summary.json"):
        assert (wd / "results/reference" / name).stat().st_size > 0
    assert (wd / "logs/simulate/random_10.log").read_text().count("steps (") >= 5
    assert (wd / "benchmarks/simulate/random_10.tsv").exists()
    # a complete study has nothing left to do
    assert planned_jobs(wd, "all") == {}

    # a solver parameter reruns the runs and what depends on them, not the reference
    deep_update_config(wd, {"numerics": {"xsph_eps": 0.25}})
    jobs = planned_jobs(wd, "all")
    assert jobs.get("simulate") == 5 and jobs.get("relax") == 1
    assert "reference" not in jobs and "initial" not in jobs
    # the jitter only concerns pseudo-random layouts: none in this study, so nothing reruns
    deep_update_config(wd, {"numerics": {"xsph_eps": 0.3}, "study": {"jitter": 0.2}})
    assert planned_jobs(wd, "all") == {}
    # a reference setting reruns the reference and the postprocessing only
    deep_update_config(wd, {"study": {"jitter": 0.3}, "reference": {"n_cells": 10}})
    jobs = planned_jobs(wd, "all")
    assert jobs.get("reference") == 1 and "simulate" not in jobs


def deep_update_config(wd: Path, changes: dict) -> None:
    config = yaml.safe_load((wd / "config.yaml").read_text())
    (wd / "config.yaml").write_text(yaml.safe_dump(deep_update(config, changes),
                                                   sort_keys=False))


def test_one_case_through_a_cluster_executor(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, TINY)
    target = "results/runs/regular_8/run.h5"
    snakemake(wd, "--profile", "profiles/local-cluster", target)
    with h5py.File(wd / target) as f:
        assert f.attrs["status"] == "complete"
    # each job ran as its own detached process through the submit script
    assert len(list((wd / "logs/local-cluster").glob("*.out"))) == 2


def test_several_seeds_run_each_random_case_once_per_seed(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, {"study": {"seeds": [1, 2]}})
    jobs = planned_jobs(wd, "all")
    # regular once (no randomness), pseudorandom and random twice each, two relaxed twins
    assert jobs["simulate"] == 4 + 2 * 4 + 2 * 4 + 2
    assert jobs["relax"] == 2
    assert planned_jobs(wd, "results/runs/random_60_s2_relaxed/run.h5") == {
        "initial": 1, "relax": 1, "simulate": 1}


def test_diverged_run_fails_its_job_and_keeps_the_last_state_aside(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, deep_update(yaml.safe_load(yaml.safe_dump(TINY)),
                                            {"numerics": {"dt": 5e-2}}))
    res = snakemake(wd, "-j1", "results/runs/random_8/run.h5", check=False)
    assert res.returncode != 0
    text = res.stdout + res.stderr
    assert "simulate random_8 failed" in text and "diverged at step" in text
    run_dir = wd / "results/runs/random_8"
    assert not (run_dir / "run.h5").exists()  # nothing downstream mistakes it for a result
    with h5py.File(run_dir / "run.diverged.h5") as f:
        assert f.attrs["status"] == "diverged"


def test_diverged_run_can_be_recorded_instead(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, deep_update(yaml.safe_load(yaml.safe_dump(TINY)), {
        "numerics": {"dt": 5e-2}, "study": {"on_divergence": "record"}}))
    snakemake(wd, "-j1", "results/runs/random_8/run.h5")
    with h5py.File(wd / "results/runs/random_8/run.h5") as f:
        assert f.attrs["status"] == "diverged"  # a whole file whose status says what happened
    assert "recorded" in (wd / "logs/simulate/random_8.log").read_text()
