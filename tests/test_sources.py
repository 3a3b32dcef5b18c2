"""Source hashes: provenance, rerun triggers and the compiled-code cache key."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import sphcore

PACKAGE = Path(sphcore.__file__).resolve().parent


def cache_dir_of(package_parent: Path) -> str:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(package_parent)
    res = subprocess.run([sys.executable, "-c", "import os, sphcore.runtime; "
                          "sphcore.runtime.configure(); "
                          "print(os.environ['NUMBA_CACHE_DIR'])"],
                         capture_output=True, text=True, env=env, cwd=package_parent,
                         check=True)
    return res.stdout.strip()


def test_editing_compiled_code_moves_the_numba_cache(tmp_path: Path) -> None:
    # Numba's own cache would keep a caller's machine code after a callee in another file
    # changed; any edit of a compiled module must therefore lead to a fresh cache directory
    shutil.copytree(PACKAGE, tmp_path / "sphcore", ignore=shutil.ignore_patterns("__pycache__"))
    before = cache_dir_of(tmp_path)
    with open(tmp_path / "sphcore" / "schemes" / "paper_equations.py", "a") as f:
        f.write("\n# an edit\n")
    after = cache_dir_of(tmp_path)
    assert before != after
    # a change elsewhere (not compiled code) keeps the cache
    with open(tmp_path / "sphcore" / "study.py", "a") as f:
        f.write("\n# an edit\n")
    assert cache_dir_of(tmp_path) == after
