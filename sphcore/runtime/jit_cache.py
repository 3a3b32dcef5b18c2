"""Where Numba keeps the compiled code of sphcore's functions: under the cache directory at the
source file's path inside the package, not at its absolute path.

Numba's own locator names a file's cache folder after its absolute directory, so a second
checkout of the same code (another clone, a CI workspace, a copy on a cluster's shared disk)
compiled everything again, a long wait for every scheme. Numba's freshness stamps are hashes of the
source file's content, and the cache directory itself is keyed on the hash of every compiled
module (sphcore.runtime.numba_cache), so any checkout with the same sources may share the files.
Selected through Numba's NUMBA_CACHE_LOCATOR_CLASSES (set by sphcore.runtime.configure).
"""

from __future__ import annotations

from pathlib import Path

from numba.core.caching import UserProvidedCacheLocator

PACKAGE_DIR = Path(__file__).resolve().parent.parent


class PackageRelativeCacheLocator(UserProvidedCacheLocator):
    """UserProvidedCacheLocator for files inside this package, keyed by package-relative
    directory; any other file is left to the next locator."""

    @classmethod
    def get_suitable_cache_subpath(cls, py_file: str) -> str:
        """sphcore[_sub...] for a file of the package (or of one of its sub-packages)."""
        rel = Path(py_file).resolve().parent.relative_to(PACKAGE_DIR)
        return "_".join(("sphcore", *rel.parts))

    @classmethod
    def from_function(cls, py_func, py_file: str):  # noqa: ANN001, ANN206 (Numba's signature)
        """A locator for functions defined in this package, None for any other."""
        if not Path(py_file).resolve().is_relative_to(PACKAGE_DIR):
            return None
        return super().from_function(py_func, py_file)  # None for a file that does not exist
