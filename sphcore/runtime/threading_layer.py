"""Which of Numba's threading layers ran the parallel passes, and a warning for the slow one.

Numba takes the first layer that loads: TBB, then OpenMP, then its own workqueue. The last is
always there and slow: a parallel loop takes far longer to start on it than on OpenMP, and a
one-thread step takes noticeably longer for both schemes (docs/performance.md; the results are
the same bits on every layer). OpenMP comes with GNU's libgomp (Debian: libgomp1), TBB from
PyPI (`pip install tbb`, which ran as fast as OpenMP here). A workflow step whose parallel
loops ran on the workqueue layer says so in its log (sphcore.runtime.logs), and so does
`sphcore run` on stderr.
"""

from __future__ import annotations

import sys

SLOW_LAYER = "workqueue"


def slow_layer_warning() -> str | None:
    """A warning when the parallel loops run so far ran on Numba's workqueue layer; None on
    another layer, or before any parallel loop has run (Numba chooses the layer then), or in
    a process that never imported Numba (which this does not import)."""
    numba = sys.modules.get("numba")
    if numba is None:
        return None
    try:
        layer = numba.threading_layer()
    except ValueError:  # no parallel loop has run yet
        return None
    if layer != SLOW_LAYER:
        return None
    return ("Numba runs the parallel passes on its workqueue threading layer (neither OpenMP "
            "nor TBB could be loaded): a step takes longer on one thread and longer still on "
            "several. Install GNU OpenMP (Debian: apt-get install libgomp1) or TBB (pip "
            "install tbb); the results do not depend on the layer.")
