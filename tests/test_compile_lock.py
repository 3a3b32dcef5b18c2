"""The compile lock: processes take turns on their first use of compiled code, never after."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

from sphcore.schemes import REGISTRY

CHILD = """
import os, sys, time
from sphcore.runtime.compile_lock import first_compile
with first_compile("entry"):
    start = time.time()
    time.sleep(float(sys.argv[1]))
    end = time.time()
with first_compile("entry"):  # the second use in a process does not take the lock
    again = time.time()
print(start, end, again)
"""


def test_first_uses_in_two_processes_do_not_overlap(tmp_path: Path) -> None:
    env = {"NUMBA_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    procs = [subprocess.Popen([sys.executable, "-c", CHILD, "1.0"], stdout=subprocess.PIPE,
                              text=True, env=env) for _ in range(2)]
    spans = []
    for p in procs:
        out, _ = p.communicate(timeout=120)
        assert p.returncode == 0
        spans.append([float(v) for v in out.split()])
    (s1, e1, _), (s2, e2, _) = sorted(spans)
    assert s2 >= e1 - 1e-3, f"the second process entered at {s2 - s1:.2f} s, before {e1 - s1:.2f}"
    assert (tmp_path / ".compile.lock").exists()


def test_a_second_use_in_the_same_process_does_not_wait(tmp_path: Path) -> None:
    env = {"NUMBA_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    holder = subprocess.Popen([sys.executable, "-c", CHILD, "3.0"], stdout=subprocess.PIPE,
                              text=True, env=env)
    time.sleep(1.0)  # the holder now has the lock for two more seconds
    code = ("from sphcore.runtime.compile_lock import _DONE, first_compile\n"
            "import time\n_DONE.add('entry')\nt = time.time()\n"
            "with first_compile('entry'):\n    print(time.time() - t)\n")
    waited = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                  env=env, timeout=60, check=True).stdout)
    holder.communicate(timeout=60)
    assert waited < 0.5


PROBE = """
from numba import njit


@njit(cache=True)
def triple(x):
    return 3.0 * x
"""

USE_PROBE = """
import sphcore.runtime
sphcore.runtime.configure()
from sphcore import cache_probe
assert cache_probe.__file__.startswith(__import__("sys").argv[1]), cache_probe.__file__
assert cache_probe.triple(2.0) == 6.0
print(sum(cache_probe.triple.stats.cache_hits.values()))
"""


def test_a_second_checkout_of_the_same_sources_reuses_the_compiled_code(tmp_path: Path) -> None:
    # Two copies of the package at different paths, with the same compiled probe function:
    # the first compiles it, the second must load it from the shared cache directory.
    package = Path(__file__).resolve().parents[1] / "sphcore"
    cache = tmp_path / "cache"
    hits = []
    for name in ("first", "second"):
        root = tmp_path / name
        shutil.copytree(package, root / "sphcore", ignore=shutil.ignore_patterns("__pycache__"))
        (root / "sphcore" / "cache_probe.py").write_text(PROBE)
        env = {"NUMBA_CACHE_DIR": str(cache), "PATH": "/usr/bin:/bin", "PYTHONPATH": str(root)}
        out = subprocess.run([sys.executable, "-c", USE_PROBE, str(root)], capture_output=True,
                             text=True, env=env, cwd=tmp_path, timeout=300, check=True)
        hits.append(int(out.stdout.split()[-1]))
    assert hits == [0, 1], f"cache hits of the probe: first copy {hits[0]}, second {hits[1]}"
    assert (cache / "sphcore").is_dir()  # filed by package-relative path, not absolute path


RUN_BOTH_SCHEMES = """
import importlib
import sphcore.runtime
sphcore.runtime.configure()
from sphcore.cavity.case import initial_particles
from sphcore.params import CaseSpec
from sphcore.schemes import REGISTRY, get_scheme
from sphcore.solver.loop import simulate

stats = []
for name, record in REGISTRY.items():  # every registered scheme
    params = record.params(steps=3)
    for threads in (1, 2):  # the serial twins and the parallel loops
        simulate(initial_particles(CaseSpec("random", 10), params), get_scheme(name), params,
                 threads=threads, progress=False)
    stats.append(importlib.import_module(f"sphcore.schemes.{name}.stepping").advance.stats)
print(sum(sum(s.cache_hits.values()) for s in stats),
      sum(sum(s.cache_misses.values()) for s in stats))
"""


def test_every_schemes_time_stepping_loads_from_the_cache_in_the_next_process(
        tmp_path: Path) -> None:
    # Anything in the compiled step that Numba cannot cache (a thread count read inside it
    # is one: a dynamic global) would have every job compile the solver again, for seconds.
    env = {"NUMBA_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    counts = []
    for _ in range(2):
        out = subprocess.run([sys.executable, "-c", RUN_BOTH_SCHEMES], capture_output=True,
                             text=True, env=env, timeout=900, check=True)
        counts.append([int(v) for v in out.stdout.split()[-2:]])
    (hits1, misses1), (hits2, misses2) = counts
    schemes = len(REGISTRY)
    assert hits1 == 0 and misses1 == schemes  # compiled once per scheme
    assert (hits2, misses2) == (schemes, 0), \
        f"second process: {hits2} cache hits, {misses2} misses"
