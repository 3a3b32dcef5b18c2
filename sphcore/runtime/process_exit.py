"""A job's process ends without the garbage collections of the interpreter's shutdown.

At exit, CPython collects its reference cycles once more, traversing every object the
process still holds. A process that has imported Numba holds a great many (its type
registries, every compiled function loaded from the cache): a short run spent a sizeable
share of its time in that exit, and next to none once its objects were frozen
(benchmarks/job_overhead.py, docs/performance.md). A job whose work is done needs none of
those collections. Freezing the objects (``gc.freeze``) in an exit handler skips them.
Everything else an exit does still runs: the other exit handlers (logging's flush and close,
h5py's), the teardown of the modules, and the C library's own exit, where HDF5 closes any
file left open.
Reference cycles left at exit are not collected, so a finalizer on one of them does not run.

For entry points only (the workflow's job scripts, the ``sphcore`` command), not for a
library import: a user's program decides how its own process ends.
"""

from __future__ import annotations

import atexit
import gc


def skip_final_collections() -> None:
    """Freeze every object when this process exits, before the shutdown's cycle collections.
    Calling it again registers nothing more (the handler is replaced, not added)."""
    atexit.unregister(gc.freeze)
    atexit.register(gc.freeze)
