"""One process at a time compiles or first loads the compiled code of the Numba cache.

Numba's on-disk cache is not safe against processes that compile and load the same functions
at the same moment: two packing jobs of a fresh study, started together by Snakemake, ended
one of them with "LLVM ERROR: Symbol not found: allocate_sched". Each process therefore takes
an exclusive lock on the cache directory around its first call of each compiled entry point
(the first chunk of a run, a zero-iteration packing call); later calls never wait, and a
process that finds the cache complete holds the lock for the time it takes to load it. The
lock is filelock's (an OS file lock, released when a killed process's file closes).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

_DONE: set[str] = set()  # entry points this process has compiled or loaded


@contextmanager
def first_compile(entry: str) -> Iterator[None]:
    """Hold the cache directory's lock while the body runs, the first time ``entry`` is used
    in this process; afterwards (or without a cache directory) do nothing."""
    cache = os.environ.get("NUMBA_CACHE_DIR")
    if entry in _DONE or not cache:
        yield
        return
    from filelock import FileLock

    path = Path(cache) / ".compile.lock"
    path.parent.mkdir(parents=True, exist_ok=True)
    with FileLock(path):
        yield
        _DONE.add(entry)
