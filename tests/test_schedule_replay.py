"""benchmarks/schedule_replay.py: a Snakemake log read back into jobs, and list scheduling of
them, on cases small enough to schedule by hand."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import pytest

from benchmarks import schedule_replay as replay_mod

T0 = dt.datetime(2026, 12, 21, 0, 0, 0)


def _stamp(s: float) -> str:
    return f"[{(T0 + dt.timedelta(seconds=s)).strftime('%a %b %d %H:%M:%S %Y')}]"


def write_log(path: Path, jobs: list[dict]) -> Path:
    """A log in Snakemake's format: each job's block at its start, 'Finished' at its end."""
    events = []
    for j in jobs:
        block = [f"localrule {j['rule']}:"]
        if j.get("inputs"):
            block.append("    input: " + ", ".join(j["inputs"]))
        block.append("    output: " + ", ".join(j["outputs"]))
        block.append(f"    jobid: {j['id']}")
        if j.get("priority"):
            block.append(f"    priority: {j['priority']}")
        if j.get("threads", 1) > 1:
            block.append(f"    threads: {j['threads']}")
        block.append("    resources: tmpdir=/tmp")
        events.append((j["start"], 0, [_stamp(j["start"]), *block, ""]))
        events.append((j["end"], 1, [_stamp(j["end"]),
                                     f"Finished jobid: {j['id']} (Rule: {j['rule']})", ""]))
    lines = ["Building DAG of jobs...", "Provided cores: 2"]
    for _, _, chunk in sorted(events, key=lambda e: (e[0], e[1])):
        lines.extend(chunk)
    path.write_text("\n".join(lines) + "\n")
    return path


def reference_case(tmp_path: Path, reference_priority: float) -> dict:
    """The reference R (1 s) that the fields job F (3 s) waits for, beside two other jobs,
    S1 (3 s) and S2 (1 s), at priority 10; 8 core-seconds, a chain R -> F of 4 s."""
    jobs = [
        {"rule": "reference", "id": 1, "outputs": ["ref.h5"], "priority": reference_priority,
         "start": 0, "end": 1},
        {"rule": "fields", "id": 2, "inputs": ["ref.h5", "run.h5"], "outputs": ["f.h5"],
         "priority": 10, "start": 1, "end": 4},
        {"rule": "simulate", "id": 3, "outputs": ["a.h5"], "priority": 10, "start": 0,
         "end": 3},
        {"rule": "simulate", "id": 4, "outputs": ["b.h5"], "priority": 10, "start": 3,
         "end": 4},
    ]
    return replay_mod.read_jobs(write_log(tmp_path / "study.log", jobs).read_text())


def test_the_log_gives_each_job_its_files_priority_and_seconds(tmp_path: Path) -> None:
    jobs = reference_case(tmp_path, 20)
    assert sorted(jobs) == [1, 2, 3, 4]
    assert [jobs[k].seconds for k in (1, 2, 3, 4)] == [1.0, 3.0, 3.0, 1.0]
    assert jobs[2].inputs == ["ref.h5", "run.h5"] and jobs[1].priority == 20.0
    # F takes R's output; run.h5 comes from no job of the log, so it adds no dependency
    assert replay_mod.dependencies(jobs) == {1: set(), 2: {1}, 3: set(), 4: set()}
    assert replay_mod.longest_chain(jobs, replay_mod.dependencies(jobs)) == 4.0
    assert replay_mod.logged_cores((tmp_path / "study.log").read_text()) == 2


@pytest.mark.parametrize("tie", [1, -1])
def test_the_reference_first_reaches_the_bound_and_last_does_not(tmp_path: Path,
                                                                 tie: int) -> None:
    """First: R and S1 start, F follows R at 1 s, S2 follows S1 at 3 s: 4 s, the bound
    max(8/2, 4). Last (priority 0): S1 and S2 start, R at 1 s, F at 2 s: 5 s."""
    first = reference_case(tmp_path, 20)
    assert replay_mod.replay(first, replay_mod.dependencies(first), 2, tie) == 4.0
    last = reference_case(tmp_path, 0)
    assert replay_mod.replay(last, replay_mod.dependencies(last), 2, tie) == 5.0


def test_a_two_thread_job_holds_both_cores(tmp_path: Path) -> None:
    """A 2 s job on two threads and a 2 s job on one cannot overlap on two cores: 4 s."""
    jobs = replay_mod.read_jobs(write_log(tmp_path / "study.log", [
        {"rule": "report", "id": 1, "outputs": ["r.pdf"], "threads": 2, "start": 2, "end": 4},
        {"rule": "tables", "id": 2, "outputs": ["t.csv"], "start": 0, "end": 2},
    ]).read_text())
    assert jobs[1].threads == 2
    assert replay_mod.replay(jobs, replay_mod.dependencies(jobs), 2, 1) == 4.0
