"""How a job's process runs: Numba's compiled-code cache (keyed on the compiled sources and
filed by package-relative path), the compile lock, the threading-layer warning and the step
logs.

Nothing here happens on ``import sphcore``: the entry points (the ``sphcore`` command, the
workflow's job scripts, the benchmarks and validation scripts, the test suite's conftest) call
``configure()`` once, before any compiled code runs. A user's own program may call it too.
"""

from __future__ import annotations


def configure() -> None:
    """Apply the process settings: Numba's keyed compiled-code cache (NUMBA_CACHE_DIR and the
    package-relative locator), unless the environment already sets them. Calling it twice
    changes nothing more."""
    from sphcore.runtime.numba_cache import use_keyed_cache

    use_keyed_cache()
