"""The package's shape: imports point one way (DESIGN.md), building the DAG stays light, and
no module outgrows its one job."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sphcore"
# part -> the parts it must never import (arrows point down only)
FORBIDDEN = {
    "solver": {"schemes", "cavity", "post", "present", "study", "reference"},
    "schemes": {"cavity", "post", "present", "study", "reference"},
    "cavity": {"post", "present", "study", "reference"},
    "post": {"present", "cavity", "schemes", "study"},
    "reference": {"post", "present", "cavity", "schemes", "solver"},
    "records": {"*"},
    "params": {"*"},
}


def _imports(path: Path) -> set[str]:
    """The sphcore parts a module imports (first component after sphcore)."""
    tree = ast.parse(path.read_text())
    rel = path.relative_to(PACKAGE).parts
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the module's package
                base = list(rel[:-1])[: len(rel) - node.level]
                parts = base + (node.module.split(".") if node.module else [])
            elif node.module and node.module.startswith("sphcore"):
                parts = node.module.split(".")[1:]
            else:
                parts = ["<external>", *(node.module or "").split(".")]
            if parts and parts[0] != "<external>":
                out.add(parts[0])
            elif parts and parts[1] == "snakemake":
                out.add("snakemake")
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("sphcore."):
                    out.add(alias.name.split(".")[1])
                if alias.name.split(".")[0] == "snakemake":
                    out.add("snakemake")
    return {p.removesuffix(".py") for p in out}


MODULES = sorted(p for p in PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_downward(path: Path) -> None:
    part = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
    imported = _imports(path) - {part}
    assert "snakemake" not in imported  # nothing in sphcore imports Snakemake
    forbidden = FORBIDDEN.get(part, set())
    if "*" in forbidden:
        assert not imported, f"{part} is a leaf but imports {imported}"
    else:
        assert not imported & forbidden, f"{path.name} imports {imported & forbidden}"


def test_building_the_dag_imports_neither_numba_nor_matplotlib(tmp_path: Path) -> None:
    # a dry run of the whole study, in a subprocess whose imported modules are then listed
    root = PACKAGE.parent
    code = (
        "import sys, runpy\n"
        f"sys.argv = ['snakemake', '-n', '-q', 'all', '-d', {str(tmp_path)!r}, '-s', "
        f"{str(root / 'Snakefile')!r}, '--configfile', {str(root / 'config.yaml')!r}]\n"
        "try:\n    runpy.run_module('snakemake', run_name='__main__')\n"
        "except SystemExit as e:\n    assert not e.code, e.code\n"
        "print(sorted(m for m in ('numba', 'matplotlib') if m in sys.modules))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "[]"


def test_writing_initial_layouts_imports_no_numba(tmp_path: Path) -> None:
    # the `initial` job of every case, for both schemes, in a fresh process: it needs the
    # scheme's walls, history and limits, not its compiled stepping
    code = (
        "import sys\n"
        "from sphcore.cavity.case import write_initial\n"
        "from sphcore.params import CaseSpec, SchemeParams, TVFParams\n"
        "for i, params in enumerate((SchemeParams(), TVFParams())):\n"
        f"    write_initial(CaseSpec('random', 20), params, {str(tmp_path)!r} + f'/{{i}}.h5')\n"
        "print(sorted(m for m in ('numba', 'matplotlib') if m in sys.modules))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "[]"
    assert (tmp_path / "0.h5").stat().st_size > 0 and (tmp_path / "1.h5").stat().st_size > 0


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_each_module_opens_with_what_it_owns(path: Path) -> None:
    doc = ast.get_docstring(ast.parse(path.read_text()))
    assert doc and len(doc.split()) >= 8, f"{path.name} needs an opening docstring"
    assert len(path.read_text().splitlines()) <= 420, f"{path.name} is over ~400 lines"
