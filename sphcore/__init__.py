"""sphcore: the lid-driven cavity SPH solver of the initial-distribution study.

SI units inside the solver; non-dimensional (x/L, u/U) in analysis outputs.
"""

import os as _os
import sys as _sys
from pathlib import Path as _Path

from .sources import JIT_MODULES as _JIT_MODULES
from .sources import source_hash as _source_hash

__version__ = "0.1.0"

# Numba's cache checks only the timestamp of the file a function is defined in, not of the
# functions it calls in other files: after an edit of one compiled module, a cached caller in
# another would keep the old code (and has crashed). Keying the cache directory on the hash of
# every file with compiled code makes any edit recompile everything that depends on it.
if "NUMBA_CACHE_DIR" not in _os.environ:
    _cache_root = _Path(_os.environ.get("XDG_CACHE_HOME", _Path.home() / ".cache"))
    _os.environ["NUMBA_CACHE_DIR"] = str(
        _cache_root / "sphcore" / f"numba-{_source_hash(_JIT_MODULES)}")
    if "numba" in _sys.modules:  # imported first: its config has already read the environment
        _sys.modules["numba"].config.CACHE_DIR = _os.environ["NUMBA_CACHE_DIR"]

# Compiled code is filed by its path inside the package (solver/jit_cache.py), so that another
# checkout of the same sources finds it; files outside the package keep Numba's own locators.
if "NUMBA_CACHE_LOCATOR_CLASSES" not in _os.environ:
    _os.environ["NUMBA_CACHE_LOCATOR_CLASSES"] = (
        "sphcore.solver.jit_cache.PackageRelativeCacheLocator,UserProvidedCacheLocator,"
        "InTreeCacheLocator,UserWideCacheLocator,IPythonCacheLocator,ZipCacheLocator")
    if "numba" in _sys.modules:
        _sys.modules["numba"].config.CACHE_LOCATOR_CLASSES = \
            _os.environ["NUMBA_CACHE_LOCATOR_CLASSES"]

# Numba's OpenMP layer (GNU libgomp here) keeps idle threads spinning at each parallel region's
# barrier (300,000 spins by default): with a few short regions per step, one core taken by another
# job made --threads 2 ten times slower than --threads 1, while passive waiting (no spin) cost
# 25 % at two threads on an idle machine. A short spin covers the gaps between one step's
# regions and gives up quickly under load: at 80^2 it ran as fast as ACTIVE idle (1.73x one
# thread) and 1.25x passive's time with a core taken (benchmarks/loaded_threads.py, README
# Performance). libgomp reads it when Numba starts its threads; explicit settings are left alone.
if "OMP_WAIT_POLICY" not in _os.environ and "GOMP_SPINCOUNT" not in _os.environ:
    _os.environ["GOMP_SPINCOUNT"] = "10000"
