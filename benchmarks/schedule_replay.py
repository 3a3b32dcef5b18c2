"""How well a local Snakemake run packed its jobs onto its cores, from the run's own log.

    python benchmarks/schedule_replay.py study.log [--cores N]

Reads every job of the log (rule, inputs, outputs, threads, priority, start and end stamps,
1 s resolution) and prints, in seconds:
- the job time the run added up (per job and per core, a job of t threads holding t cores);
- the bound no order can beat: the larger of its core-seconds over the cores and its longest
  chain of dependent jobs;
- the replay: list scheduling of the same jobs with the same durations and the logged
  priorities (whenever a core is free, the ready job of highest priority that fits starts),
  ties broken both ways, since Snakemake's own tie-break is not stated;
- the run's wall time from its first job's start to its last job's end, and the core-seconds
  left idle in it.
A job depends on every job whose outputs it takes as inputs, which the log lists. The replay
leaves out the scheduler's own time between jobs, so a real run ends a few seconds after it.
"""

from __future__ import annotations

import argparse
import datetime as dt
import heapq
import re
from dataclasses import dataclass, field
from pathlib import Path

STAMP = re.compile(r"^\[(\w{3} \w{3} +\d+ [\d:]+ \d{4})\]$")
RULE = re.compile(r"^(?:local)?rule (\w+):$")
FINISHED = re.compile(r"^Finished job(?:id:)? (\d+)")
CORES = re.compile(r"^Provided cores: (\d+)", re.M)


def logged_cores(text: str) -> int | None:
    """The cores a run was given, as the text of its log states them (None if it does not)."""
    m = CORES.search(text)
    return int(m.group(1)) if m else None


@dataclass
class Job:
    """One job of the log: its rule, files, threads, priority and times [s from the start]."""

    rule: str
    jobid: int = -1
    inputs: list[str] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)
    threads: int = 1
    priority: float = 0.0
    start: float = 0.0
    end: float | None = None

    @property
    def seconds(self) -> float:
        return (self.end or self.start) - self.start


def read_jobs(text: str) -> dict[int, Job]:
    """The jobs a Snakemake log's text started, keyed by job id, with start and end in seconds
    from the log's first time stamp."""
    jobs: dict[int, Job] = {}
    t0 = now = None
    current: Job | None = None
    for line in text.splitlines():
        if m := STAMP.match(line):
            now = dt.datetime.strptime(m.group(1), "%a %b %d %H:%M:%S %Y")
            t0 = t0 or now
            continue
        seconds = (now - t0).total_seconds() if now else 0.0
        if m := RULE.match(line):
            current = Job(m.group(1), start=seconds)
            continue
        if m := FINISHED.match(line):
            if (job := jobs.get(int(m.group(1)))) is not None:
                job.end = seconds
            continue
        if current is None or not line.startswith("    "):
            current = None
            continue
        key, _, value = line.strip().partition(": ")
        if key == "input":
            current.inputs = [v.strip() for v in value.split(",")]
        elif key == "output":
            current.outputs = [v.strip() for v in value.split(",")]
        elif key == "threads":
            current.threads = int(value)
        elif key == "priority":
            current.priority = float(value)
        elif key == "jobid":
            current.jobid = int(value)
            jobs[current.jobid] = current
    return {k: j for k, j in jobs.items() if j.end is not None}


def dependencies(jobs: dict[int, Job]) -> dict[int, set[int]]:
    """For each job, the jobs that made one of its inputs."""
    maker = {out: k for k, j in jobs.items() for out in j.outputs}
    return {k: {maker[i] for i in j.inputs if i in maker and maker[i] != k}
            for k, j in jobs.items()}


def longest_chain(jobs: dict[int, Job], deps: dict[int, set[int]]) -> float:
    """The longest chain of dependent jobs [s]."""
    finish: dict[int, float] = {}

    def end_of(k: int) -> float:
        if k not in finish:
            finish[k] = max((end_of(d) for d in deps[k]), default=0.0) + jobs[k].seconds
        return finish[k]

    return max((end_of(k) for k in jobs), default=0.0)


def replay(jobs: dict[int, Job], deps: dict[int, set[int]], cores: int, tie: int) -> float:
    """Makespan [s] of list scheduling on ``cores`` with the logged priorities; ties go to the
    lower job id (tie = 1) or the higher (tie = -1)."""
    waiting = {k: len(d) for k, d in deps.items()}  # unfinished inputs of each job
    needed_by: dict[int, list[int]] = {k: [] for k in deps}
    for k, d in deps.items():
        for maker in d:
            needed_by[maker].append(k)
    ready = {k for k, n in waiting.items() if n == 0}
    running: list[tuple[float, int]] = []
    free, now, done = cores, 0.0, 0
    while done < len(jobs):
        fits = [k for k in ready if min(jobs[k].threads, cores) <= free]
        if fits:
            k = min(fits, key=lambda j: (-jobs[j].priority, tie * j))
            ready.discard(k)
            free -= min(jobs[k].threads, cores)
            heapq.heappush(running, (now + jobs[k].seconds, k))
            continue
        now, k = heapq.heappop(running)
        free += min(jobs[k].threads, cores)
        done += 1
        for other in needed_by[k]:
            waiting[other] -= 1
            if waiting[other] == 0:
                ready.add(other)
    return now


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("log", type=Path, help="the log of a finished local Snakemake run")
    parser.add_argument("--cores", type=int, default=None,
                        help="the run's cores (default: as its log states them, else 2)")
    args = parser.parse_args()
    text = args.log.read_text()
    args.cores = args.cores or logged_cores(text) or 2
    jobs = read_jobs(text)
    if not jobs:
        raise SystemExit(f"{args.log}: no finished jobs found (is it a Snakemake log?)")
    deps = dependencies(jobs)
    job_s = sum(j.seconds for j in jobs.values())
    core_s = sum(j.seconds * min(j.threads, args.cores) for j in jobs.values())
    chain = longest_chain(jobs, deps)
    wall = max(j.end or 0.0 for j in jobs.values()) - min(j.start for j in jobs.values())
    print(f"jobs {len(jobs)}, {job_s:.0f} job-s, {core_s:.0f} core-s on {args.cores} cores")
    print(f"bound {max(core_s / args.cores, chain):.0f} s (core-s / cores "
          f"{core_s / args.cores:.0f} s, longest chain {chain:.0f} s)")
    print(f"replay with the logged priorities: {replay(jobs, deps, args.cores, 1):.0f} s "
          f"(ties to the lower job id), {replay(jobs, deps, args.cores, -1):.0f} s (higher)")
    print(f"the run: {wall:.0f} s, {args.cores * wall - core_s:.0f} core-s idle")


if __name__ == "__main__":
    main()
