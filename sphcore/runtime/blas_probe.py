"""A job's process loads Numba's type registries without importing SciPy's linear algebra.

When Numba loads its registries (at a process's first compiled call, or its first load from
the cache), ``numba.np.arraymath`` imports ``scipy.linalg.cython_blas`` only to learn whether a
BLAS is there: a large part of what that loading costs a short run (benchmarks/job_overhead.py,
docs/performance.md), because it imports all of ``scipy.linalg``. The answer decides
one thing only (Numba 0.68's ``_HAVE_BLAS``): whether a compiled ``np.correlate`` or
``np.convolve`` of float arrays sums with BLAS's dot or with a loop of Numba's own. sphcore's
compiled code calls neither (tests/test_blas_probe.py reads every compiled function's source
to say so), so a job process answers "no BLAS" and skips the import. The import is blocked
only while that one module runs: afterwards ``scipy.linalg`` imports as usual, and Numba's
``np.dot`` and ``np.linalg.*``, which import BLAS themselves when they compile, work.
Where ``scipy.linalg`` is already imported there is nothing to save and nothing is changed.

For entry points only (the workflow's job scripts, the ``sphcore`` command), as
sphcore.runtime.process_exit: a user's own program keeps Numba's answer as it is.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
from types import ModuleType

PROBING_MODULE = "numba.np.arraymath"  # the Numba module whose import probes for BLAS
PROBED_MODULE = "scipy.linalg.cython_blas"  # what it imports to probe


class _ProbeSkippingLoader(importlib.abc.Loader):
    """The probing module's own loader, run with the probed module unimportable."""

    def __init__(self, loader: importlib.abc.Loader) -> None:
        self.loader = loader

    def __getattr__(self, name: str):  # noqa: ANN204 (get_source, get_data, ... as the loader's)
        return getattr(self.loader, name)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self.loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        # None in sys.modules makes an import raise ModuleNotFoundError, which Numba takes
        # for "no BLAS"; the parent package scipy.linalg is not imported either
        sys.modules[PROBED_MODULE] = None
        try:
            self.loader.exec_module(module)
        finally:
            if sys.modules.get(PROBED_MODULE, False) is None:
                del sys.modules[PROBED_MODULE]


class _ProbeSkippingFinder(importlib.abc.MetaPathFinder):
    """Finds the probing module as the path finder does, with the loader above. (It stays in
    sys.meta_path: removing itself while the import system iterates that list would make the
    import skip the finder after it.)"""

    def find_spec(self, name: str, path=None, target=None):  # noqa: ANN001, ANN201 (importlib's)
        if name != PROBING_MODULE or "scipy.linalg" in sys.modules:
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path, target)
        if spec is None or spec.loader is None:
            return None
        spec.loader = _ProbeSkippingLoader(spec.loader)
        return spec


_FINDER = _ProbeSkippingFinder()


def skip_numba_blas_probe() -> None:
    """Let Numba's registries load in this process without SciPy's BLAS probe (see above).
    No effect once they are loaded; calling it again installs nothing more."""
    if _FINDER not in sys.meta_path and PROBING_MODULE not in sys.modules:
        sys.meta_path.insert(0, _FINDER)
