"""Hashes of sphcore's own sources: provenance in output files, rerun triggers in the
workflow, and the key of the compiled-code cache. Imports nothing heavy (no Numba)."""

from __future__ import annotations

import hashlib
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent

# The parts whose code decides a run's numbers: a change to any of them must rerun the runs.
# A name is a module ("params") or a sub-package ("solver": every module in it).
SOLVER_MODULES = ("params", "records", "solver", "schemes", "cavity")
# The parts holding Numba-compiled code (the compiled-code cache is keyed on them).
JIT_MODULES = ("solver", "schemes")


def source_files(modules: tuple[str, ...] | None = None) -> list[Path]:
    """The .py files of the named modules or sub-packages (all of sphcore for None), sorted;
    an unknown name is an error, so a renamed module cannot silently hash nothing."""
    if modules is None:
        return sorted(PACKAGE_DIR.rglob("*.py"))
    files: set[Path] = set()
    for name in modules:
        target = PACKAGE_DIR / name
        if target.is_dir():
            files.update(target.rglob("*.py"))
        elif target.with_suffix(".py").is_file():
            files.add(target.with_suffix(".py"))
        else:
            raise ValueError(f"source_hash: sphcore has no module or sub-package {name!r}")
    return sorted(files)


def source_hash(modules: tuple[str, ...] | None = None) -> str:
    """sha256 over the sources' paths (relative to the package) and contents, 16 hex digits.

    ``modules`` restricts it to those modules or sub-packages (e.g. SOLVER_MODULES); None
    hashes all of sphcore.
    """
    digest = hashlib.sha256()
    for path in source_files(modules):
        digest.update(path.relative_to(PACKAGE_DIR).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


# What shapes the report besides its code: the template, its CSS and the figure captions
REPORT_ASSET_DIRS = (PACKAGE_DIR / "present" / "captions",
                     PACKAGE_DIR.parent / "workflow" / "report")


def asset_hash(dirs: tuple[Path, ...] = REPORT_ASSET_DIRS) -> str:
    """sha256 over the names and contents of every file in ``dirs`` (not recursive; a missing
    directory adds nothing), 16 hex digits: a rerun trigger for the rules whose output a
    template, stylesheet or caption shapes (they are not Python, so source_hash misses them)."""
    digest = hashlib.sha256()
    for folder in dirs:
        if not folder.is_dir():
            continue
        for path in sorted(p for p in folder.iterdir() if p.is_file()):
            digest.update(f"{folder.name}/{path.name}".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]

