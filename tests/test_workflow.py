"""The Snakemake workflow, run for real on copies of the repository's workflow in tmp dirs."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]

TINY = {
    "study": {"schemes": ["paper", "tvf", "delta"], "distributions": ["regular", "random"],
              "resolutions": [8, 10], "seeds": [1]},
    "packing": {"cases": [], "max_iterations": 200},
    "numerics": {"snapshots": 2, "paper": {"steps": 60}, "tvf": {"steps": 60},
                 "delta": {"steps": 60}},
    "relaxation": {"cases": ["random_10"], "min_steps": 10, "max_steps": 100},
    "reference": {"n_cells": 8, "grid_n": 21, "line_n": 101},
    "postprocessing": {"grid_n": 10, "dpi": 60},
}
SCHEMES = ("paper", "tvf", "delta")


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


def snakemake(workdir: Path, *args: str, check: bool = True,
              env: dict | None = None) -> subprocess.CompletedProcess:
    res = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=workdir,
                         capture_output=True, text=True, timeout=1200,
                         env={**os.environ, **(env or {})})
    if check and res.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{res.stdout}\n{res.stderr}")
    return res


def planned_jobs(workdir: Path, *targets: str, env: dict | None = None) -> dict[str, int]:
    """Rule -> job count of a dry run (the 'Job stats' table)."""
    res = snakemake(workdir, "-n", *targets, env=env)
    text = res.stdout + res.stderr
    if "Nothing to be done" in text:
        return {}
    counts = {}
    for line in text.splitlines():
        m = re.match(r"^\s*([A-Za-z_]\w*)\s+(\d+)\s*$", line)
        if m and m.group(1) != "total":
            counts[m.group(1)] = int(m.group(2))
    return counts


def test_default_study_plan(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path)
    jobs = planned_jobs(wd, "all")
    # per scheme (paper, tvf, delta): 3 layouts x 4 resolutions + random_60_relaxed +
    # random_60_packed, so 42 runs
    assert jobs == {"initial": 3 * 12, "relax": 3, "pack": 3, "simulate": 3 * 14,
                    "paraview": 42, "reference": 1, "fields": 42, "tables": 1, "figures": 3,
                    "headline_figure": 1, "layout_quality": 1, "animate": 42,
                    "animation_strip": 3, "report": 1, "all": 1}
    # the sensitivity study is its own target: 2 paper, 2 tvf and 2 delta variants x 2 layouts
    # x 2 n
    sens = planned_jobs(wd, "sensitivity")
    assert sens["simulate_variant"] == 24 and sens["fields_variant"] == 24
    assert "report" not in sens and "animate" not in sens


def test_a_two_regime_study_plans_each_regime_below_its_name(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, {"study": {"regimes": [
        {"reynolds": 1, "t_end": 0.6}, {"name": "re100", "reynolds": 100, "t_end": 10.0}]}})
    jobs = planned_jobs(wd, "all")
    # every run, its fields and the per-regime steps twice; one table set, one comparison
    assert jobs == {"initial": 2 * 36, "relax": 2 * 3, "pack": 2 * 3, "simulate": 2 * 42,
                    "paraview": 2 * 42, "reference": 2, "fields": 2 * 42, "tables": 1,
                    "figures": 2 * 3,
                    "headline_figure": 2, "layout_quality": 1, "animate": 2 * 42,
                    "animation_strip": 2 * 3, "report": 2, "regimes": 1, "all": 1}
    assert planned_jobs(wd, "results/runs/paper/re100_random_60_relaxed/run.h5") == {
        "initial": 1, "relax": 1, "simulate": 1}
    # each regime's reference: Stokes at Re = 1, Navier-Stokes at Re = 100
    res = snakemake(wd, "-n", "-p", "results/reference/re100/stokes.h5",
                    "results/reference/re1_t0.6/stokes.h5")
    assert "re100" in res.stdout and "re1_t0.6" in res.stdout
    smk = subprocess.run(
        [sys.executable, "-c", "import json, yaml; from sphcore.study.config import "
         "validate_config; from sphcore.study.regimes import regimes; c = yaml.safe_load("
         "open('config.yaml')); validate_config(c, 'workflow/schemas/config.schema.yaml'); "
         "print(json.dumps([[r.name, r.navier_stokes] for r in regimes(c)]))"],
        cwd=wd, capture_output=True, text=True, check=True)
    assert smk.stdout.strip() == '[["re1_t0.6", false], ["re100", true]]'


def test_the_largest_cases_are_scheduled_first(tmp_path: Path) -> None:
    """Priorities of a dry run: each run at its resolution n, the relaxation and packing that
    precede a run (and the layouts they start from) half a step above; above every run, the
    reference solve first, then the closing chain (tables, figures, report; the short headline
    figure just below), then each run's fields and animation; the fillers (layout quality,
    strips) 0."""
    res = snakemake(make_workdir(tmp_path), "-n", "all")
    got = {}
    for rule, block in re.findall(r"^(?:local)?rule (\w+):\n((?:    .*\n)+)",
                                  res.stdout + res.stderr, flags=re.M):
        priority = re.search(r"^    priority: ([\d.]+)$", block, flags=re.M)
        if priority:  # a dry run prints a job's priority only where it is not 0
            wildcards = re.search(r"^    wildcards: (.*)$", block, flags=re.M)
            got[(rule, wildcards.group(1) if wildcards else "")] = float(priority.group(1))
    runs = {wc: p for (rule, wc), p in got.items() if rule == "simulate"}
    assert len(runs) == 42
    for wc, p in runs.items():
        assert p == int(re.search(r"case=\w+?_(\d+)", wc).group(1))
    assert got[("relax", "scheme=tvf, relaxed_case=random_60_relaxed")] == 60.5
    assert got[("pack", "scheme=paper, packed_case=random_60_packed")] == 60.5
    assert got[("initial", "scheme=paper, base=regular_80")] == 80.5
    by_rule = {}
    for (rule, _), p in got.items():
        by_rule.setdefault(rule, set()).add(p)
    top = max(runs.values()) + 0.5  # the largest run's layout
    one = {rule: ps.pop() for rule, ps in by_rule.items() if len(ps) == 1}
    for rule in ("tables", "figures", "report"):
        assert one[rule] == one["tables"], rule
    # a headline figure takes a third of a figures job: after them
    assert (one["reference"] > one["tables"] > one["headline_figure"] > one["fields"]
            > one["animate"] > top)
    assert not any(rule in ("layout_quality", "animation_strip") for rule, _ in got)


def test_existing_sensitivity_results_become_inputs_of_the_report(tmp_path: Path) -> None:
    """Once the sensitivity table exists the report depends on it: `all` then plans the
    sensitivity chain too (here: a table with nothing behind it, so all of it), and keeps the
    report's section current."""
    wd = make_workdir(tmp_path)
    (wd / "results" / "sensitivity").mkdir(parents=True)
    (wd / "results" / "sensitivity" / "sensitivity.csv").write_text("scheme\n")
    jobs = planned_jobs(wd, "all")
    assert jobs["sensitivity_table"] == 1 and jobs["simulate_variant"] == 24
    assert jobs["report"] == 1


def test_single_case_target_plans_only_that_case(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path)
    for scheme in SCHEMES:
        assert planned_jobs(wd, f"results/runs/{scheme}/random_60/run.h5") == {
            "initial": 1, "simulate": 1}
        assert planned_jobs(wd, f"results/runs/{scheme}/random_60_relaxed/run.h5") == {
            "initial": 1, "relax": 1, "simulate": 1}


@pytest.mark.parametrize(("change", "key"), [
    ({"study": {"distributions": ["regular", "hexagonal"]}}, "study.distributions[1]"),
    ({"study": {"resolutions": [0, 20]}}, "study.resolutions[0]"),
    ({"study": {"jitter": 1.2}}, "study.jitter"),
    ({"study": {"schemes": ["paper", "isph"]}}, "study.schemes[1]"),
    ({"numerics": {"paper": {"dt": 0.0}}}, "numerics.paper.dt"),
    ({"numerics": {"paper": {"stepz": 10}}}, "numerics.paper"),
    ({"numerics": {"tvf": {"xsph_eps": 0.3}}}, "numerics.tvf"),  # a paper key under tvf
    ({"numerics": {"tvf": {"sound_speed": "fast"}}}, "numerics.tvf.sound_speed"),
    ({"numerics": {"paper": {"steps": 7500.0}}}, "numerics.paper.steps"),
    ({"numerics": {"paper": {"wall_p1": 3}}}, "numerics.paper.wall_p1"),
    ({"physics": {"length": float("inf")}}, "physics.length"),
    ({"relaxation": {"cases": ["random_50"]}}, "relaxation.cases[0]"),
])
def test_bad_config_fails_fast_naming_the_key(tmp_path: Path, change: dict, key: str) -> None:
    wd = make_workdir(tmp_path, change)
    res = snakemake(wd, "-n", "all", check=False)
    assert res.returncode != 0
    text = res.stdout + res.stderr
    assert f"config key {key}" in text, text[-2000:]
    assert "Traceback" not in text
    assert not (wd / "results").exists()


def test_config_messages_say_what_to_do(tmp_path: Path) -> None:
    # YAML reads 2e-5 as a string: the message says how to write it
    wd = make_workdir(tmp_path)
    text = re.sub(r"dt: 2\.0e-0?5", "dt: 2e-5", (wd / "config.yaml").read_text())
    assert "dt: 2e-5" in text
    (wd / "config.yaml").write_text(text)
    res = snakemake(wd, "-n", "all", check=False)
    assert res.returncode != 0 and "write it with a decimal point" in res.stderr + res.stdout
    assert "2.0e-5" in res.stderr + res.stdout
    # a key given twice in one block is refused, naming it (YAML would keep the last)
    (wd / "config.yaml").write_text(text.replace("dt: 2e-5", "dt: 2.0e-5\n    dt: 1.0e-5"))
    res = snakemake(wd, "-n", "all", check=False)
    assert res.returncode != 0 and "config key 'dt' is given twice" in res.stderr + res.stdout
    # a wrong value on the command line is not blamed on config.yaml alone
    (tmp_path / "b").mkdir()
    wd2 = make_workdir(tmp_path / "b")
    res = snakemake(wd2, "-n", "all", "--config", "study={'jitter': 2}", check=False)
    assert res.returncode != 0 and "--config" in res.stderr + res.stdout


def test_tiny_study_end_to_end(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, TINY)
    snakemake(wd, "-j2", "all")
    cases = ["regular_8", "regular_10", "random_8", "random_10", "random_10_relaxed"]
    for scheme in SCHEMES:
        for case in cases:
            with h5py.File(wd / f"results/runs/{scheme}/{case}/run.h5") as f:
                assert f.attrs["status"] == "complete"
                assert f.attrs["steps_done"] == 60
                assert f.attrs["case_id"] == case
                assert f.attrs["scheme"] == scheme
        run_dir = wd / f"results/runs/{scheme}/random_10_relaxed"
        with h5py.File(run_dir / "relax.h5") as g:
            assert g.attrs["stage"] == "relaxation"
        with h5py.File(run_dir / "run.h5") as f, h5py.File(run_dir / "relax.h5") as g:
            # the sheared run starts from the relaxed positions, at rest
            assert (f["initial/x"][()] == g["final/x"][()]).all()
            assert (f["initial/v"][()] == 0).all()
        assert (wd / f"logs/simulate/{scheme}/random_10.log").read_text().count("steps (") >= 5
        # each run's ParaView view beside it, reading that run file
        assert "run.h5:/snapshots/" in (run_dir / "run.xdmf").read_text()
        assert (run_dir / "run.xdmf.h5").stat().st_size > 0
        assert (wd / f"benchmarks/simulate/{scheme}/random_10.tsv").exists()
    for name in ("stokes.h5", "centreline_u.csv", "centreline_v.csv", "summary.json"):
        assert (wd / "results/reference" / name).stat().st_size > 0
    # the tables carry both schemes, and the claims are decided per scheme
    metrics = pd.read_csv(wd / "results/tables/metrics.csv")
    assert sorted(set(metrics["scheme"])) == sorted(SCHEMES) and len(metrics) == 15
    assert set(metrics["case_id"]) == set(cases)
    claims = pd.read_csv(wd / "results/tables/claims.csv")
    assert list(claims.columns[:2]) == ["scheme", "claim_id"]
    assert sorted(claims.groupby("scheme")["claim_id"].apply(list).iloc[0]) == [1, 2, 3, 4, 5, 6]
    assert set(claims["verdict"]) <= {"reproduced", "not reproduced", "partly reproduced",
                                      "undecided", "inconclusive", "not evaluable"}
    html = (wd / "results/report/summary.html").read_text()
    assert "tvf" in html and "paper" in html
    # no path of the machine that ran it: the config file is named relative to the checkout
    for folder in {str(wd), str(wd.resolve()), str(ROOT)}:
        assert folder not in html, folder
    # a complete study has nothing left to do
    assert planned_jobs(wd, "all") == {}
    # Snakemake's own report opens and carries the captions from their one source
    res = snakemake(wd, "--report", "smk_report.html")
    assert "Undefined substitution" not in res.stderr and "ERROR/" not in res.stderr
    text = (wd / "smk_report.html").read_text()
    caption_dir = ROOT / "sphcore/present/captions"
    for name in ("fig1_initial", "fig_schemes"):
        first = " ".join((caption_dir / f"{name}.rst").read_text().split()[:6])
        assert first in " ".join(text.split()), name

    # a paper parameter reruns the paper runs and what depends on them, not tvf, not the
    # reference, not the layouts
    deep_update_config(wd, {"numerics": {"paper": {"xsph_eps": 0.25}}})
    jobs = planned_jobs(wd, "all")
    assert jobs.get("simulate") == 5 and jobs.get("relax") == 1 and jobs.get("fields") == 5
    assert "reference" not in jobs and "initial" not in jobs
    # the jitter only concerns pseudo-random layouts: none in this study, so nothing reruns
    deep_update_config(wd, {"numerics": {"paper": {"xsph_eps": 0.3}}, "study": {"jitter": 0.2}})
    assert planned_jobs(wd, "all") == {}
    # two keys of a block swapped (no value changed): nothing reruns
    config = yaml.safe_load((wd / "config.yaml").read_text())
    config["relaxation"] = dict(reversed(list(config["relaxation"].items())))
    (wd / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    assert planned_jobs(wd, "all") == {}
    # an identical copy of the config given with --configfile reruns nothing
    (wd / "copy.yaml").write_text((wd / "config.yaml").read_text())
    assert planned_jobs(wd, "all", "--configfile", "copy.yaml") == {}
    # a figure setting reruns the figures and the report only
    deep_update_config(wd, {"study": {"jitter": 0.3}, "postprocessing": {"dpi": 61}})
    assert planned_jobs(wd, "all") == {"figures": len(SCHEMES), "headline_figure": 1,
                                       "layout_quality": 1,
                                       "report": 1, "all": 1}
    # a reference setting reruns the reference and the postprocessing only
    deep_update_config(wd, {"postprocessing": {"dpi": 60}, "reference": {"n_cells": 10}})
    jobs = planned_jobs(wd, "all")
    assert jobs.get("reference") == 1 and "simulate" not in jobs


def test_a_small_two_regime_study_carries_both_regimes_to_its_tables_and_report(
        tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, _tiny({
        "study": {"schemes": ["paper", "tvf"], "on_divergence": "record",
                  "regimes": [{"reynolds": 1, "t_end": 0.06},
                              {"reynolds": 100, "t_end": 0.1}]},
        "relaxation": {"cases": []}, "postprocessing": {"animations": False}}))
    snakemake(wd, "-j2", "all")
    names = sorted(["re1_t0.06", "re100_t0.1"])
    for table in ("metrics", "metrics_over_time", "metrics_summary", "profiles", "claims",
                  "claim_parts", "claims_over_time"):
        df = pd.read_csv(wd / f"results/tables/{table}.csv")
        assert "regime" in df and "reynolds" in df, table
        if table != "claim_parts":  # no claim has a part below claim_min_n = 40
            assert sorted(set(df["regime"])) == names, table
            assert list(df.columns[:3]) == ["scheme", "regime", "reynolds"], table
    claims = pd.read_csv(wd / "results/tables/claims.csv")
    assert claims.groupby(["scheme", "regime"]).size().to_dict() == {
        (s, r): 6 for s in ("paper", "tvf") for r in names}
    metrics = pd.read_csv(wd / "results/tables/metrics.csv")
    ends = metrics.groupby("regime")["final_time_s"].max()
    assert ends["re1_t0.06"] == pytest.approx(0.06, rel=0.05)
    assert ends["re100_t0.1"] == pytest.approx(0.1, rel=0.05)
    with h5py.File(wd / "results/runs/paper/re100_t0.1_regular_10/run.h5") as f:
        params = json.loads(f.attrs["params"])
        assert params["eta"] == pytest.approx(1e-5) and params["dt"] is None  # from limits
    with h5py.File(wd / "results/runs/paper/re1_t0.06_regular_10/run.h5") as f:
        assert json.loads(f.attrs["params"])["dt"] == 2e-5  # the paper's, in its regime
    regimes = pd.read_csv(wd / "results/tables/regimes.csv")
    assert sorted(zip(regimes["regime"], regimes["scheme"], strict=True)) == sorted(
        (r, s) for r in names for s in ("paper", "tvf"))
    # the regime table quotes the claims' convention: per side, the mean over the complete
    # runs and the last three stored instants of metrics_over_time (no side: no ratio)
    series = pd.read_csv(wd / "results/tables/metrics_over_time.csv")
    series = series[(series["start"] == "layout") & (series["status"] == "complete")]
    ns = sorted(set(series["n"]))[-2:]
    for row in regimes.to_dict("records"):
        mine = series[(series["regime"] == row["regime"]) & (series["scheme"] == row["scheme"])]
        last = mine[mine["instant"] >= mine["instant"].max() - 2]
        for n in ns:
            side = last[last["n"] == n].groupby("distribution")["profile_noise_over_U"].mean()
            if "random" in side and "regular" in side:
                assert row[f"noise_ratio_{n}"] == pytest.approx(
                    side["random"] / side["regular"], rel=1e-12)
            else:  # e.g. a random start that diverged at Re = 100
                assert math.isnan(row[f"noise_ratio_{n}"])
    summary = (wd / "results/report/summary.html").read_text()
    assert "Re = 1 " in summary and "Re = 100 " in summary
    for name in names:
        assert (wd / f"results/report/{name}/summary.pdf").stat().st_size > 0
        assert f"{name}/summary.html" in summary  # linked from the opening page
        for ref in ("stokes.h5", "summary.json"):
            assert (wd / f"results/reference/{name}/{ref}").exists()
    assert "Re = 100" in (wd / "results/report/re100_t0.1/summary.html").read_text()
    assert planned_jobs(wd, "all") == {}


def test_without_pdf_support_the_report_is_the_html_and_says_why(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, _tiny({
        "study": {"schemes": ["paper"], "resolutions": [8]}, "relaxation": {"cases": []},
        "postprocessing": {"animations": False}}))
    res = snakemake(wd, "-j2", "all", env={"SPHCORE_PDF": "0"})
    assert "no PDF report: SPHCORE_PDF=0 asks for the HTML report alone" in res.stderr
    assert (wd / "results/report/summary.html").stat().st_size > 0
    assert not (wd / "results/report/summary.pdf").exists()
    assert "no PDF report" in (wd / "logs/report.log").read_text()


def deep_update_config(wd: Path, changes: dict) -> None:
    config = yaml.safe_load((wd / "config.yaml").read_text())
    (wd / "config.yaml").write_text(yaml.safe_dump(deep_update(config, changes),
                                                   sort_keys=False))


def test_one_case_through_a_cluster_executor(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, TINY)
    target = "results/runs/tvf/regular_8/run.h5"
    snakemake(wd, "--profile", "profiles/local-cluster", target)
    with h5py.File(wd / target) as f:
        assert f.attrs["status"] == "complete"
    # each job ran as its own detached process through the submit script
    assert len(list((wd / "logs/local-cluster").glob("*.out"))) == 2


def test_several_seeds_run_each_random_case_once_per_seed(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, {"study": {"seeds": [1, 2], "schemes": ["paper"]}})
    jobs = planned_jobs(wd, "all")
    # regular once (no randomness), pseudorandom and random twice each, two relaxed and two
    # packed twins
    assert jobs["simulate"] == 4 + 2 * 4 + 2 * 4 + 2 + 2
    assert jobs["relax"] == 2 and jobs["pack"] == 2
    assert planned_jobs(wd, "results/runs/paper/random_60_s2_relaxed/run.h5") == {
        "initial": 1, "relax": 1, "simulate": 1}


def _tiny(changes: dict) -> dict:
    return deep_update(yaml.safe_load(yaml.safe_dump(TINY)), changes)


def test_diverged_run_fails_its_job_and_keeps_the_last_state_aside(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, _tiny({"numerics": {"paper": {"dt": 5e-2}}}))
    res = snakemake(wd, "-j1", "results/runs/paper/random_8/run.h5", check=False)
    assert res.returncode != 0
    text = res.stdout + res.stderr
    run_dir = wd / "results/runs/paper/random_8"
    assert "simulate paper/random_8 failed" in text and "diverged at step" in text
    assert f"{run_dir.relative_to(wd)}/run.diverged.h5" in text  # names the file it kept
    assert not (run_dir / "run.h5").exists()  # nothing downstream mistakes it for a result
    with h5py.File(run_dir / "run.diverged.h5") as f:
        assert f.attrs["status"] == "diverged"
    # a later good attempt removes what the failed one left
    deep_update_config(wd, {"numerics": {"paper": {"dt": 2e-5}}})
    snakemake(wd, "-j1", "results/runs/paper/random_8/run.h5")
    assert sorted(p.name for p in run_dir.iterdir()) == ["initial.h5", "run.h5"]


def test_diverged_run_can_be_recorded_instead(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, _tiny({"numerics": {"paper": {"dt": 5e-2}},
                                       "study": {"on_divergence": "record"}}))
    snakemake(wd, "-j1", "results/runs/paper/random_8/run.h5")
    with h5py.File(wd / "results/runs/paper/random_8/run.h5") as f:
        assert f.attrs["status"] == "diverged"  # a whole file whose status says what happened
    assert "recorded" in (wd / "logs/simulate/paper/random_8.log").read_text()


@pytest.mark.parametrize("policy", ["fail", "record"])
def test_a_diverged_relaxation_follows_the_policy(tmp_path: Path, policy: str) -> None:
    # the lid is still while relaxing: only an absurd dt makes the wall force blow it up
    wd = make_workdir(tmp_path, _tiny({"numerics": {"paper": {"dt": 5e-2}},
                                       "study": {"on_divergence": policy,
                                                 "resolutions": [10], "schemes": ["paper"]}}))
    target = "results/runs/paper/random_10_relaxed/run.h5"
    res = snakemake(wd, "-j2", target, check=policy == "record")
    run_dir = wd / "results/runs/paper/random_10_relaxed"
    if policy == "fail":
        assert res.returncode != 0 and "relax paper/random_10_relaxed failed" in res.stderr
        assert not (run_dir / "relax.h5").exists()
        with h5py.File(run_dir / "relax.diverged.h5") as f:
            assert f.attrs["status"] == "diverged"
    else:
        # the study goes on: the relaxed case is a recorded outcome, marked diverged
        with h5py.File(run_dir / "relax.h5") as f:
            assert f.attrs["status"] == "diverged"
        with h5py.File(run_dir / "run.h5") as f:
            assert f.attrs["status"] == "diverged" and f.attrs["steps_done"] == 0
            assert "relaxation" in f.attrs["message"]


def test_a_damaged_run_file_fails_clearly_and_is_rerun(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, _tiny({"study": {"schemes": ["paper"]}}))
    snakemake(wd, "-j2", "all")
    run = wd / "results/runs/paper/random_10/run.h5"
    size = run.stat().st_size
    with open(run, "r+b") as f:
        f.truncate(size // 2)
    res = snakemake(wd, "-j2", "all", check=False)
    text = res.stdout + res.stderr
    assert res.returncode != 0
    assert f"{run.relative_to(wd)}" in text and "damaged" in text
    assert "Traceback" not in (wd / "logs/fields/paper/random_10.log").read_text()
    # never a DAG that looks complete: the case itself is planned again
    jobs = planned_jobs(wd, "all")
    assert jobs.get("simulate") == 1 and jobs.get("fields") == 1
    snakemake(wd, "-j2", "all")
    assert planned_jobs(wd, "all") == {}


def test_editing_analysis_code_reruns_the_analysis_not_the_runs(tmp_path: Path) -> None:
    wd = make_workdir(tmp_path, _tiny({"study": {"schemes": ["paper"], "resolutions": [8]},
                                       "relaxation": {"cases": []}}))
    shutil.copytree(ROOT / "sphcore", wd / "sphcore",
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = {"PYTHONPATH": str(wd)}
    snakemake(wd, "-j2", "all", env=env)
    with open(wd / "sphcore/files/xdmf.py", "a") as f:
        f.write("\n# an edit\n")
    assert planned_jobs(wd, "all", env=env) == {"paraview": 2, "all": 1}  # the views alone
    with open(wd / "sphcore/post/metrics.py", "a") as f:
        f.write("\n# an edit\n")
    jobs = planned_jobs(wd, "all", env=env)
    assert "simulate" not in jobs and "initial" not in jobs and "reference" not in jobs
    assert jobs["fields"] == 2 and jobs["tables"] == 1 and jobs["report"] == 1
    with open(wd / "sphcore/schemes/paper/equations.py", "a") as f:
        f.write("\n# an edit\n")
    assert planned_jobs(wd, "all", env=env)["simulate"] == 2


def test_a_changed_template_or_caption_reruns_the_report(tmp_path: Path) -> None:
    """The report rule's ``assets`` param hashes the template, stylesheet and captions: one
    changed byte in any of them changes it (and so reruns the report), a file elsewhere not."""
    from sphcore.sources import REPORT_ASSET_DIRS, asset_hash

    assert {d.name for d in REPORT_ASSET_DIRS} == {"captions", "report"}
    assert all(d.is_dir() and any(d.iterdir()) for d in REPORT_ASSET_DIRS)
    dirs = []
    for d in REPORT_ASSET_DIRS:
        shutil.copytree(d, tmp_path / d.name)
        dirs.append(tmp_path / d.name)
    before = asset_hash(tuple(dirs))
    assert before == asset_hash(REPORT_ASSET_DIRS)  # the copy hashes as the original
    (tmp_path / "elsewhere.txt").write_text("not an asset")
    assert asset_hash(tuple(dirs)) == before
    css = tmp_path / "report" / "summary.css"
    css.write_text(css.read_text() + " ")
    assert asset_hash(tuple(dirs)) != before
    report_rules = (ROOT / "workflow" / "rules" / "report.smk").read_text()
    assert report_rules.count("assets=REPORT_ASSETS_HASH") == 2  # report and regimes
