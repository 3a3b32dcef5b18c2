"""Report appendix, provenance: the configuration (annotated YAML, printed once), the code
(git commit, or outside git the sphcore version and source hash), the package versions and
the machine, everything needed to rerun the study exactly."""

from __future__ import annotations

import base64
import importlib.metadata
import json
import os
import platform
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sphcore import __version__
from sphcore.present.report.formatting import PathLike, table
from sphcore.sources import source_hash

PACKAGES = (
    "numpy", "numba", "scipy", "h5py", "pandas", "matplotlib", "scikit-fem", "snakemake",
    "jinja2", "weasyprint", "pyyaml",
)


PACKAGE_ROOT = Path(__file__).resolve().parents[3]
NO_GIT = "not a git checkout"


def git_info(repo_dir: PathLike | None) -> dict[str, str]:
    """Commit of the project and whether tracked files differ from it; outside git (or
    without git) both say so, and ``in_git`` is empty."""
    out = {"commit": NO_GIT, "dirty": NO_GIT, "in_git": ""}
    if repo_dir is None:
        return out
    try:
        head = subprocess.run(["git", "-C", str(repo_dir), "rev-parse", "HEAD"],
                              capture_output=True, text=True, timeout=20, check=True)
        out["commit"] = head.stdout.strip()
        out["in_git"] = "yes"
        status = subprocess.run(
            # --no-optional-locks: reading the status must not rewrite the index
            ["git", "--no-optional-locks", "-C", str(repo_dir), "status", "--porcelain",
             "--untracked-files=no"],
            capture_output=True, text=True, timeout=20, check=True)
        out["dirty"] = "yes (uncommitted changes to tracked files)" if status.stdout.strip() \
            else "no"
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def package_versions(names: Sequence[str] = PACKAGES) -> dict[str, str]:
    """Installed version of each distribution ('not installed' when absent)."""
    out = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def config_yaml(config: Mapping[str, Any]) -> str:
    """The configuration as plain YAML text (the download a rerun starts from)."""
    import yaml

    plain = json.loads(json.dumps(config, default=str))
    return yaml.safe_dump(plain, sort_keys=False, allow_unicode=True, width=100)


def code_identity(git: Mapping[str, str]) -> str:
    """How the code is identified: the commit in a git checkout, else version + source hash."""
    if git.get("in_git"):
        return f"commit {git['commit'][:12]}"
    return f"sphcore {__version__}, source hash {source_hash()}"


def shown_path(path: PathLike, repo_dir: PathLike | None) -> str:
    """A file as the report names it: relative to the checkout when inside it, else by its
    name (an absolute path of the machine that ran the study means nothing to a reader)."""
    path = Path(path)
    for base in (repo_dir, PACKAGE_ROOT):
        if base is not None:
            try:
                return path.resolve().relative_to(Path(base).resolve()).as_posix()
            except ValueError:
                continue
    return path.name


def provenance_section(config: Mapping[str, Any], config_files: Sequence[PathLike],
                       repo_dir: PathLike | None, annotated: str | None = None,
                       run_attrs: Mapping[str, Mapping[str, Any]] | None = None
                       ) -> dict[str, Any]:
    """Everything needed to rerun this report's study exactly. The code is that of the
    sphcore package that renders the report (its checkout's git state when it is one, else
    its version and source hash); ``repo_dir`` is tried first for git."""
    text = config_yaml(config)
    git = git_info(repo_dir)
    if not git["in_git"]:
        git = git_info(PACKAGE_ROOT)
    versions = package_versions()
    machine = {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cpu count": str(os.cpu_count()),
        "python": sys.version.split()[0],
    }
    rows = [
        ["sphcore version", __version__],
        ["sphcore source hash", source_hash()],
        ["git commit", git["commit"] if git["in_git"] else
         f"{NO_GIT}: the code is identified by the sphcore version and source hash"],
        ["uncommitted changes", git["dirty"] if git["in_git"] else "–"],
        ["configuration files", ", ".join(shown_path(p, repo_dir) for p in config_files) or
         "none (the configuration was passed directly)"],
    ] + [[f"machine: {k}", v] for k, v in machine.items()] + [
        [f"package: {k}", v] for k, v in versions.items()]
    meta = None
    if run_attrs:
        keys = [("sphcore_version", "sphcore version"), ("source_hash", "source hash"),
                ("solver_hash", "solver hash"), ("created", "created")]
        meta = {"header": ["relaxation file"] + [label for _, label in keys],
                "rows": [[{"text": name, "cls": "mono", "title": ""}] + [
                    {"text": str(a.get(k, "–")), "cls": "mono", "title": ""}
                    for k, _ in keys] for name, a in run_attrs.items()], "cls": "meta"}
    return {
        "table": table(["item", "value"], [[{"text": a, "cls": "key", "title": ""},
                                             {"text": b, "cls": "mono", "title": ""}]
                                            for a, b in rows]),
        "config_text": annotated or text,
        "config_uri": "data:text/yaml;base64," + base64.b64encode(text.encode()).decode(),
        "commit": git["commit"],
        "in_git": bool(git["in_git"]),
        "dirty": git["dirty"],
        "identity": code_identity(git),
        "version": __version__,
        "source_hash": source_hash(),
        "run_meta": meta,
    }
