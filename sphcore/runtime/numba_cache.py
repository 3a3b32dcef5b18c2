"""Where a job's process keeps Numba's compiled code: a cache directory keyed on the hash of
every module with compiled code, read through a locator that files code by its path inside
the package (sphcore.runtime.jit_cache).

Numba's cache checks only the timestamp of the file a function is defined in, not of the
functions it calls in other files: after an edit of one compiled module, a cached caller in
another would keep the old code (and has crashed). Keying the directory on the hash of every
compiled module makes any edit recompile everything that depends on it.
"""

from __future__ import annotations

import os
import sys
from collections.abc import MutableMapping
from pathlib import Path

from sphcore.sources import JIT_MODULES, source_hash

LOCATORS = ("sphcore.runtime.jit_cache.PackageRelativeCacheLocator,UserProvidedCacheLocator,"
            "InTreeCacheLocator,UserWideCacheLocator,IPythonCacheLocator,ZipCacheLocator")


def cache_dir(environ: MutableMapping[str, str] | None = None) -> Path:
    """The keyed cache directory: $XDG_CACHE_HOME (or ~/.cache)/sphcore/numba-<hash>."""
    env = os.environ if environ is None else environ
    root = Path(env.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return root / "sphcore" / f"numba-{source_hash(JIT_MODULES)}"


def use_keyed_cache() -> None:
    """Set NUMBA_CACHE_DIR and NUMBA_CACHE_LOCATOR_CLASSES unless the environment already
    sets them; a Numba imported before this call has its configuration updated too."""
    numba = sys.modules.get("numba")
    if "NUMBA_CACHE_DIR" not in os.environ:
        os.environ["NUMBA_CACHE_DIR"] = str(cache_dir())
        if numba is not None:  # imported first: its config has already read the environment
            numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
    if "NUMBA_CACHE_LOCATOR_CLASSES" not in os.environ:
        os.environ["NUMBA_CACHE_LOCATOR_CLASSES"] = LOCATORS
        if numba is not None:
            numba.config.CACHE_LOCATOR_CLASSES = LOCATORS
