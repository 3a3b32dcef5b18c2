"""The package's shape (docs/design.md): imports point one way and form no circle, no module
outside sphcore/schemes/ names a scheme or reaches into a scheme's folder, ``import sphcore``
changes no environment variable, every document the project cites is in the repository, each
equation cites its section, building the DAG stays light, and no module outgrows its one job."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from sphcore.schemes import REGISTRY

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "sphcore"
# part -> the sphcore parts it may import (arrows point down only); "<root>" is sphcore itself
ALLOWED = {
    "params": set(), "records": set(), "sources": set(), "lazy_names": set(),
    "runtime": {"records", "sources"},
    "solver": {"records", "runtime"},
    "schemes": {"params", "records", "solver"},
    "files": {"<root>", "records", "solver", "sources"},
    "cavity": {"files", "params", "records", "runtime", "schemes", "solver"},
    "study": {"params", "schemes"},
    "reference": {"files", "lazy_names"},
    "post": {"files", "lazy_names", "params", "records", "schemes", "solver"},
    "present": {"<root>", "files", "params", "post", "records", "schemes", "sources", "study"},
    "cli": {"<root>", "cavity", "files", "params", "records", "runtime", "schemes", "study"},
}
MODULES = sorted(PACKAGE.rglob("*.py"))
SCHEMES_DIR = PACKAGE / "schemes"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported_modules(path: Path) -> set[str]:
    """The sphcore modules a file imports (dotted, relative imports resolved), and
    "snakemake" when it imports Snakemake."""
    tree = ast.parse(path.read_text())
    package = _module_name(path) if path.name == "__init__.py" else \
        _module_name(path).rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, *([base] if base else [])])
            names.append(base)
            names += [f"{base}.{a.name}" for a in node.names]  # "from pkg import module"
        elif isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        for name in names:
            if name.split(".")[0] == "snakemake":
                out.add("snakemake")
            elif name.split(".")[0] == "sphcore":
                out.add(name)
    return out


def _known(name: str) -> str | None:
    """The module or package a dotted name refers to (a name imported from a module is
    dropped back to its module), None if it is not one of sphcore's."""
    parts = name.split(".")
    while parts:
        path = ROOT.joinpath(*parts)
        if path.with_suffix(".py").is_file() or (path / "__init__.py").is_file():
            return ".".join(parts)
        parts.pop()
    return None


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "<root>"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_downward(path: Path) -> None:
    part = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
    if part == "__init__":
        part = "<root>"
    imported = _imported_modules(path)
    assert "snakemake" not in imported  # nothing in sphcore imports Snakemake
    parts = {_part(m) for m in filter(None, map(_known, imported))} - {part}
    assert part in ALLOWED or part == "<root>", f"{part} is a new part: give it its floor here"
    extra = parts - ALLOWED.get(part, set())
    assert not extra, f"{path.relative_to(PACKAGE)} imports {sorted(extra)}"


@pytest.mark.parametrize("path", [p for p in MODULES if not p.is_relative_to(SCHEMES_DIR)],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_only_the_registry_of_the_schemes_is_imported_from_outside(path: Path) -> None:
    # outside sphcore/schemes/ a scheme is reached through the registry (sphcore.schemes),
    # never through its folder
    reached = {m for m in filter(None, map(_known, _imported_modules(path)))
               if m.startswith("sphcore.schemes.") and m != "sphcore.schemes.record"}
    assert not reached, f"{path.relative_to(PACKAGE)} reaches into {sorted(reached)}"


def test_no_module_outside_the_schemes_names_a_scheme() -> None:
    names = "|".join(map(re.escape, REGISTRY))
    literal = re.compile(rf"[\"']({names})[\"']")
    offenders = [f"{p.relative_to(PACKAGE)}:{k}: {line.strip()}"
                 for p in MODULES if not p.is_relative_to(SCHEMES_DIR)
                 for k, line in enumerate(p.read_text().splitlines(), 1)
                 if literal.search(line)]
    assert not offenders, "read these from the registry instead:\n" + "\n".join(offenders)


def test_the_scheme_rule_would_catch_a_named_scheme(tmp_path: Path) -> None:
    # the rule's pattern finds a scheme named in quotes in either quote style
    names = "|".join(map(re.escape, REGISTRY))
    literal = re.compile(rf"[\"']({names})[\"']")
    first = next(iter(REGISTRY))
    assert literal.search(f'if scheme == "{first}":') and literal.search(f"x = '{first}'")
    assert not literal.search(f"{first}_figures = 1")


def test_the_package_has_no_import_circle() -> None:
    graph: dict[str, set[str]] = {}
    for path in MODULES:
        name = _module_name(path)
        graph[name] = {m for m in filter(None, map(_known, _imported_modules(path)))
                       if m != name}
    # a package's __init__ importing its own modules is not a circle through them
    for name, deps in graph.items():
        graph[name] = {d for d in deps if not name.startswith(d + ".")}
    state: dict[str, int] = {}
    stack: list[str] = []
    circles: list[list[str]] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                circles.append([*stack[stack.index(dep):], dep])
            elif dep not in state:
                visit(dep)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)
    assert not circles, "import circles: " + "; ".join(" -> ".join(c) for c in circles)


def test_importing_sphcore_changes_no_environment_variable() -> None:
    code = ("import os, sys\nbefore = dict(os.environ)\n"
            "import sphcore, sphcore.schemes, sphcore.study.config, sphcore.post.config\n"
            "changed = {k for k in set(before) | set(os.environ) "
            "if before.get(k) != os.environ.get(k)}\nprint(sorted(changed))\n")
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("NUMBA_", "GOMP_", "OMP_"))}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip() == "[]"
    # and the entry points' one call does set them
    res = subprocess.run([sys.executable, "-c", "import os, sphcore.runtime as r\n"
                          "r.configure()\nprint(os.environ['NUMBA_CACHE_DIR'])"],
                         capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)
    assert res.returncode == 0 and "sphcore" in res.stdout, res.stderr[-2000:]


CITING = [*PACKAGE.rglob("*.py"), *(ROOT / "tests").rglob("*.py"), *(ROOT / "workflow").rglob("*"),
          ROOT / "Snakefile", ROOT / "config.yaml", *(ROOT / "config").glob("*"),
          *(ROOT / "validation").glob("*.py"), *(ROOT / "benchmarks").glob("*.py"),
          ROOT / "Makefile"]
DOCUMENT = re.compile(r"(?<![\w/.-])((?:[\w.-]+/)*[\w.-]+\.md)\b")


def test_every_cited_document_is_in_the_repository() -> None:
    missing = []
    for path in CITING:
        if not path.is_file() or "__pycache__" in path.parts:
            continue
        for k, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            for doc in DOCUMENT.findall(line):
                # a bare name may be a path's last part under docs/ (a Path join)
                if "://" in line or not ((ROOT / doc).is_file() or (ROOT / "docs" / doc).is_file()):
                    missing.append(f"{path.relative_to(ROOT)}:{k}: {doc}")
    assert not missing, "cited but not in the repository:\n" + "\n".join(missing)
    outside = "../" + "shared"  # a folder beside the repository (spelled so as not to match)
    assert not [p for p in CITING if p.is_file() and outside in p.read_text(errors="replace")]


def _headings(doc: Path) -> list[str]:
    """A document's section headings (## and ###), lower case, parentheses removed."""
    out = []
    for line in doc.read_text().splitlines():
        if line.startswith(("## ", "### ")):
            out.append(re.sub(r"\s*\([^)]*\)", "", line.lstrip("#").strip()).lower())
    return out


@pytest.mark.parametrize("name", list(REGISTRY))
def test_each_equation_cites_a_section_of_its_document(name: str) -> None:
    record = REGISTRY[name]
    doc = ROOT / record.spec
    assert doc.is_file(), f"{name}: spec {record.spec} is missing"
    headings = _headings(doc)
    tree = ast.parse((SCHEMES_DIR / name / "equations.py").read_text())
    inline = [f for f in tree.body if isinstance(f, ast.FunctionDef)
              and any("inline" in ast.unparse(d) for d in f.decorator_list)]
    assert inline, f"{name} has no inline equation functions"
    for fn in inline:
        text = ast.get_docstring(fn) or ""
        label = text.split(":", 1)[0] if ":" in text.split(".")[0] else ""
        section = re.sub(r"\s*\([^)]*\)", "", label.split(",")[0]).strip().lower()
        assert section and any(h.startswith(section) for h in headings), \
            f"{name}.{fn.name} cites {label!r}, not a section of {record.spec}"


def test_building_the_dag_imports_neither_numba_nor_matplotlib(tmp_path: Path) -> None:
    # a dry run of the whole study, in a subprocess whose imported modules are then listed
    code = (
        "import sys, runpy\n"
        f"sys.argv = ['snakemake', '-n', '-q', 'all', '-d', {str(tmp_path)!r}, '-s', "
        f"{str(ROOT / 'Snakefile')!r}, '--configfile', {str(ROOT / 'config.yaml')!r}]\n"
        "try:\n    runpy.run_module('snakemake', run_name='__main__')\n"
        "except SystemExit as e:\n    assert not e.code, e.code\n"
        "print(sorted(m for m in ('numba', 'matplotlib') if m in sys.modules))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "[]"


def test_writing_initial_layouts_imports_no_numba(tmp_path: Path) -> None:
    # the `initial` job of every case, for every scheme, in a fresh process: it needs the
    # scheme's walls, history and limits, not its compiled stepping
    code = (
        "import sys\n"
        "from sphcore.cavity.case import write_initial\n"
        "from sphcore.params import CaseSpec\n"
        "from sphcore.schemes import REGISTRY\n"
        "for name, record in REGISTRY.items():\n"
        f"    write_initial(CaseSpec('random', 20), record.params(), {str(tmp_path)!r} + "
        "f'/{name}.h5')\n"
        "print(sorted(m for m in ('numba', 'matplotlib') if m in sys.modules))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "[]"
    for name in REGISTRY:
        assert (tmp_path / f"{name}.h5").stat().st_size > 0


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_each_module_opens_with_what_it_owns(path: Path) -> None:
    doc = ast.get_docstring(ast.parse(path.read_text()))
    assert doc and len(doc.split()) >= 8, f"{path.name} needs an opening docstring"
    assert len(path.read_text().splitlines()) <= 420, f"{path.name} is over ~400 lines"
