"""How a job's process runs: Numba's compiled-code cache, OpenMP's idle spinning, a process
exit without the final collections, Numba's registries without SciPy's BLAS probe, the
compile lock, the threading-layer warning and the step logs.

Nothing here happens on ``import sphcore``: the entry points (the ``sphcore`` command, the
workflow's job scripts, the benchmarks and validation scripts, the test suite's conftest) call
``configure()`` once, before any compiled code runs. A user's own program may call it too.
"""

from __future__ import annotations

import os


def configure(*, job: bool = True) -> None:
    """Apply the process settings: the keyed Numba cache and a short OpenMP spin always;
    with ``job``, also the exit without final collections and the skipped BLAS probe (for
    a process that ends when its work is done). Settings the environment already makes are
    left alone; calling it twice changes nothing more."""
    from sphcore.runtime.numba_cache import use_keyed_cache

    use_keyed_cache()
    # libgomp keeps idle threads spinning at each parallel region's barrier (300,000 spins by
    # default): one core taken by another job then made two threads far slower than one.
    # A short spin covers the gaps between one step's regions and gives up quickly under load
    # (benchmarks/loaded_threads.py; docs/performance.md). Read when Numba starts its threads.
    if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
        os.environ["GOMP_SPINCOUNT"] = "10000"
    if job:
        from sphcore.runtime.blas_probe import skip_numba_blas_probe
        from sphcore.runtime.process_exit import skip_final_collections

        skip_final_collections()
        skip_numba_blas_probe()
