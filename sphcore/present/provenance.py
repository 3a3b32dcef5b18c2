"""Report section 8, provenance: the configuration as YAML, the git commit, the package
versions and the machine, everything needed to rerun the study exactly."""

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

from .. import __version__
from ..sources import source_hash
from .formatting import PathLike, table

PACKAGES = (
    "numpy", "numba", "scipy", "h5py", "pandas", "matplotlib", "scikit-fem", "snakemake",
    "jinja2", "weasyprint", "pyyaml",
)


def git_info(repo_dir: PathLike | None) -> dict[str, str]:
    """Commit of the project and whether tracked files differ from it ('unknown' without git)."""
    out = {"commit": "unknown", "dirty": "unknown"}
    if repo_dir is None:
        return out
    try:
        head = subprocess.run(["git", "-C", str(repo_dir), "rev-parse", "HEAD"],
                              capture_output=True, text=True, timeout=20, check=True)
        out["commit"] = head.stdout.strip()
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
    """The configuration as YAML text."""
    import yaml

    plain = json.loads(json.dumps(config, default=str))
    return yaml.safe_dump(plain, sort_keys=False, allow_unicode=True, width=100)


def provenance_section(config: Mapping[str, Any], config_files: Sequence[PathLike],
                       repo_dir: PathLike | None) -> dict[str, Any]:
    """Everything needed to rerun this report's study exactly."""
    text = config_yaml(config)
    files = []
    for path in config_files:
        p = Path(path)
        files.append({"path": str(path),
                      "text": p.read_text() if p.exists() else "(file not found)"})
    git = git_info(repo_dir)
    versions = package_versions()
    machine = {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or "–",
        "cpu count": str(os.cpu_count()),
        "python": sys.version.split()[0],
    }
    rows = [
        ["sphcore version", __version__],
        ["sphcore source hash", source_hash()],
        ["git commit", git["commit"]],
        ["uncommitted changes", git["dirty"]],
    ] + [[f"machine: {k}", v] for k, v in machine.items()] + [
        [f"package: {k}", v] for k, v in versions.items()]
    return {
        "table": table(["item", "value"], [[{"text": a, "cls": "key", "title": ""},
                                             {"text": b, "cls": "mono", "title": ""}]
                                            for a, b in rows]),
        "config_text": text,
        "config_uri": "data:text/yaml;base64," + base64.b64encode(text.encode()).decode(),
        "config_files": files,
        "commit": git["commit"],
        "dirty": git["dirty"],
        "version": __version__,
        "source_hash": source_hash(),
    }
