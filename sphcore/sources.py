"""Hashes of sphcore's own sources: provenance in output files, rerun triggers in the
workflow, and the key of the compiled-code cache. Imports nothing heavy (no Numba)."""

from __future__ import annotations

import hashlib
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent

# The modules whose code decides a run's numbers: a change to any of them must rerun the runs.
SOLVER_MODULES = ("cavity", "integrate", "kernels", "neighbours", "params", "particles", "relax",
                  "run", "scheme")
# The modules holding Numba-compiled code (the compiled-code cache is keyed on them).
JIT_MODULES = ("integrate", "kernels", "neighbours", "scheme")


def source_hash(modules: tuple[str, ...] | None = None) -> str:
    """sha256 over sphcore's .py sources (names and contents), first 16 hex digits.

    ``modules`` restricts it to those module names (e.g. SOLVER_MODULES); None hashes them all.
    """
    digest = hashlib.sha256()
    for path in sorted(PACKAGE_DIR.glob("*.py")):
        if modules is not None and path.stem not in modules:
            continue
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]
