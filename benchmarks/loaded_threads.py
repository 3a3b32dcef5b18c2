"""Solver run time at 1 and 2 threads on an idle machine and with one core kept busy, for several
Numba threading-layer settings: how badly a shared (loaded) node degrades a threaded run.

    python benchmarks/loaded_threads.py [--n 40] [--steps 1000] [--repeats 3] [--threads 1 2]
        [--loads idle busy] [--settle 30] [--settings default NUMBA_THREADING_LAYER=workqueue
                             NUMBA_THREADING_LAYER=omp,OMP_WAIT_POLICY=passive ...]

A setting is ``default`` (the environment as it is) or comma-separated ``NAME=VALUE`` pairs put
into the environment of each solver run (``NAME=`` with no value removes NAME). For each setting
the script runs ``sphcore run --distribution random`` once to load (or compile) the Numba cache;
then, ``repeats`` times over, every setting at every load and thread count (repeats outermost,
so that on a shared machine each median draws on separate stretches of time). It prints the
median of

* ``wall s``: the CLI's wall time, process start to exit (imports and cache loading included);
* ``ms/step``: the solver loop's own time per step (the run file's ``wall_seconds`` attribute);
* ``x load``: the wall time over the same setting's idle 1-thread wall time;
* ``same``: whether final/x and final/v of every repeat equal those of the first 1-thread run
  bit for bit (``yes``/``NO``);
* ``other``: cores used on average by processes other than the solver during its runs (from
  /proc/stat less the solver's own CPU time; the busy loops count here): a check that an
  "idle" run really had the machine to itself on a shared node;
* ``layer``: the threading layer numba picks under the setting (a tiny parallel probe run with
  sphcore imported first, so that any defaults the package sets apply).

Load ``busy`` is ``--busy`` background processes running a ``while`` busy loop (one by default:
one of two cores taken), started for that block of runs and always killed in a ``finally``
block (SIGTERM runs it too; a busy loop also stops by itself if this script dies). Every solver
run has a ``--timeout`` (a run that exceeds it is killed and shown as
``timeout``), so the script stops by itself and leaves nothing running. The run files go to a
temporary directory that is removed at the end.
"""

from __future__ import annotations

import argparse
import os
import resource
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

# a busy loop that also ends by itself once this script is gone (however it ended)
BUSY_LOOP = "import os\nparent = os.getppid()\nwhile os.getppid() == parent: pass"
PROBE = """\
import sphcore.runtime, numba, numpy as np
sphcore.runtime.configure()
@numba.njit(parallel=True)
def f(a):
    s = 0.0
    for i in numba.prange(a.size):
        s += a[i]
    return s
f(np.ones(64))
print(numba.threading_layer())
"""


def parse_setting(text: str) -> dict[str, str | None]:
    """``default`` -> {}; ``A=1,B=`` -> {"A": "1", "B": None} (None: remove from the env)."""
    if text == "default":
        return {}
    out: dict[str, str | None] = {}
    for pair in text.split(","):
        name, sep, value = pair.partition("=")
        if not sep or not name:
            raise SystemExit(f"loaded_threads: setting {text!r}: expected NAME=VALUE pairs")
        out[name] = value if value else None
    return out


def environment(setting: dict[str, str | None]) -> dict[str, str]:
    env = dict(os.environ)
    for name, value in setting.items():
        if value is None:
            env.pop(name, None)
        else:
            env[name] = value
    return env


def busy_seconds() -> float:
    """CPU seconds all processors have spent busy since boot (nan off Linux)."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except OSError:
        return float("nan")
    user, nice, system, _idle, _iowait, irq, softirq, steal = (int(v) for v in fields[:8])
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def probe_layer(env: dict[str, str], timeout: float) -> str:
    try:
        done = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                              text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout"
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines()
        return "error: " + (lines[-1] if lines else f"exit {done.returncode}")
    return done.stdout.strip().splitlines()[-1]


class Runner:
    def __init__(self, args: argparse.Namespace, workdir: Path) -> None:
        self.args = args
        self.workdir = workdir
        self.count = 0

    def run(self, env: dict[str, str], threads: int) -> tuple[float, float, float, Path | None]:
        """(CLI wall s, solver s per step, cores used by others, run file) of one run;
        (inf, nan, nan, None) on failure."""
        self.count += 1
        out = self.workdir / f"run{self.count}.h5"
        cmd = [str(self.args.sphcore), "run", "--distribution", "random", "--n",
               str(self.args.n), "--steps", str(self.args.steps), "--threads", str(threads),
               "--quiet", "-o", str(out)]
        failed = float("inf"), float("nan"), float("nan"), None
        cpu0, own0, t0 = busy_seconds(), children_cpu(), time.perf_counter()
        try:
            done = subprocess.run(cmd, env=env, capture_output=True, text=True,
                                  timeout=self.args.timeout)
        except subprocess.TimeoutExpired:  # subprocess.run has killed the solver
            return failed
        wall = time.perf_counter() - t0
        others = (busy_seconds() - cpu0 - (children_cpu() - own0)) / wall
        if done.returncode != 0:
            lines = done.stderr.strip().splitlines()
            print(f"  run failed ({done.returncode}): {lines[-1] if lines else ''}",
                  file=sys.stderr)
            return failed
        with h5py.File(out, "r") as f:
            per_step = float(f.attrs["wall_seconds"]) / max(1, int(f.attrs["steps_done"]))
        return wall, per_step, max(0.0, others), out


def final_state(path: Path) -> tuple[np.ndarray, np.ndarray]:
    with h5py.File(path, "r") as f:
        return f["final/x"][()], f["final/v"][()]


def start_busy(count: int, nice: int) -> list[subprocess.Popen]:
    prefix = ["nice", "-n", str(nice)] if nice else []
    procs = []
    try:
        for _ in range(count):
            procs.append(subprocess.Popen([*prefix, sys.executable, "-c", BUSY_LOOP],
                                          stdin=subprocess.DEVNULL, start_new_session=True))
    except BaseException:
        stop_busy(procs)
        raise
    time.sleep(0.5)  # let the scheduler place them
    return procs


def stop_busy(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.kill()
    for p in procs:
        p.wait()


def wait_quiet(threshold: float, limit: float) -> None:
    """Wait at most ``limit`` s for other processes to use under ``threshold`` cores over a
    1 s sample (at once when limit is 0, or off Linux)."""
    if limit <= 0:
        return
    deadline = time.monotonic() + limit
    while True:
        cpu0 = busy_seconds()
        time.sleep(1.0)
        used = busy_seconds() - cpu0
        if not used >= threshold or time.monotonic() >= deadline:  # nan: give up at once
            return


def _terminate(signum: int, _frame: object) -> None:
    raise SystemExit(128 + signum)  # run the finally blocks: kill the busy loops, remove files


def main() -> None:
    signal.signal(signal.SIGTERM, _terminate)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40, help="particles per side (default 40)")
    ap.add_argument("--steps", type=int, default=1000, help="steps per run (default 1000)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per cell (default 3)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--loads", nargs="+", choices=("idle", "busy"), default=["idle", "busy"])
    ap.add_argument("--settings", nargs="+", default=["default"],
                    help="threading settings, e.g. default NUMBA_THREADING_LAYER=workqueue "
                         "NUMBA_THREADING_LAYER=omp,OMP_WAIT_POLICY=passive")
    ap.add_argument("--busy", type=int, default=1, help="busy-loop processes (default 1)")
    ap.add_argument("--busy-nice", type=int, default=0, help="nice level of the busy loops")
    ap.add_argument("--settle", type=float, default=0.0,
                    help="before each block of runs, wait up to this many seconds for other "
                         "processes to use under 0.2 cores (default 0: do not wait)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per solver run")
    ap.add_argument("--sphcore", type=Path, default=Path(sys.executable).with_name("sphcore"),
                    help="the solver CLI (default: sphcore beside this Python)")
    args = ap.parse_args()
    settings = [(text, parse_setting(text)) for text in args.settings]
    envs = {text: environment(setting) for text, setting in settings}

    # cells[(setting, load, threads)] = list of (wall, s/step, others, same as reference)
    cells: dict[tuple[str, str, int], list[tuple[float, float, float, bool]]] = {}
    layers: dict[str, str] = {}
    reference: tuple[np.ndarray, np.ndarray] | None = None
    with tempfile.TemporaryDirectory(prefix="loaded_threads_") as tmp:
        runner = Runner(args, Path(tmp))
        for text, _ in settings:
            layers[text] = probe_layer(envs[text], args.timeout)
            runner.run(envs[text], max(args.threads))  # warm-up: load or compile the cache
        # repeats outermost: on a shared machine each cell's median then draws on
        # `repeats` separate stretches of time, not on one
        for rep in range(args.repeats):
            for text, _ in settings:
                for load in args.loads:
                    wait_quiet(0.2, args.settle)
                    busy = start_busy(args.busy, args.busy_nice) if load == "busy" else []
                    try:
                        for threads in args.threads:
                            wall, per_step, other, out = runner.run(envs[text], threads)
                            same = out is not None
                            if out is not None:
                                x, v = final_state(out)
                                out.unlink()
                                if reference is None and threads == 1:
                                    reference = (x, v)
                                if reference is not None:
                                    same = bool(np.array_equal(x, reference[0])
                                                and np.array_equal(v, reference[1]))
                            cells.setdefault((text, load, threads), []).append(
                                (wall, per_step, other, same))
                            print(f"[{rep + 1}/{args.repeats}] {text} {load} {threads} "
                                  f"thread(s): {wall:.2f} s, other load {other:.2f}",
                                  file=sys.stderr, flush=True)
                    finally:
                        stop_busy(busy)

    width = max(8, *(len(text) for text, _ in settings))
    print(f"n={args.n}, steps={args.steps}, median of {args.repeats}, "
          f"{len(os.sched_getaffinity(0))} usable cores, busy loops: {args.busy}")
    print(f"{'setting':<{width}} {'layer':<10} {'load':<5} {'thr':>3} {'wall s':>8} "
          f"{'ms/step':>8} {'x load':>7} {'other':>5} {'same':>4}")
    for text, _ in settings:
        base = cells.get((text, "idle", min(args.threads)))
        base_wall = statistics.median(r[0] for r in base) if base else float("nan")
        for load in args.loads:
            for threads in args.threads:
                runs = cells[(text, load, threads)]
                wall = statistics.median(r[0] for r in runs)
                wall_s = "timeout" if wall == float("inf") else f"{wall:.2f}"
                same = "yes" if all(r[3] for r in runs) else "NO"
                print(f"{text:<{width}} {layers[text]:<10} {load:<5} {threads:3d} "
                      f"{wall_s:>8} {1e3 * statistics.median(r[1] for r in runs):8.3f} "
                      f"{wall / base_wall:7.2f} {statistics.median(r[2] for r in runs):5.2f} "
                      f"{same:>4}")


if __name__ == "__main__":
    from sphcore.runtime import configure

    configure()
    main()
