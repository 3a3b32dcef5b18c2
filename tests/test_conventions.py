"""What a user of the Snakemake and Python ecosystems expects to find: the environment this
suite runs in is exactly the lock file, the conda route installs the same lock, the config's
documentation is written from its schema, the licence, citation and changelog are there and
well-formed, and the catalog's description names the flags a user needs."""

from __future__ import annotations

import re
from datetime import date
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def locked_versions() -> dict[str, str]:
    """name -> version of every package in requirements.lock (names normalised)."""
    out = {}
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9_.\-]+)(\[[^\]]*\])?==([^\s;\\]+)", line)
        if m:
            out[re.sub(r"[-_.]+", "-", m.group(1)).lower()] = m.group(3)
    return out


def test_every_locked_package_is_installed_at_its_locked_version() -> None:
    locked = locked_versions()
    assert len(locked) > 80 and {"numpy", "numba", "h5py", "snakemake"} <= set(locked)
    wrong = {}
    for name, want in locked.items():
        try:
            got = version(name)
        except PackageNotFoundError:
            got = "missing"
        if got != want:
            wrong[name] = (got, want)
    assert not wrong, f"installed vs locked (make test installs the lock): {wrong}"


def test_every_locked_package_has_a_hash() -> None:
    text = (ROOT / "requirements.lock").read_text()
    blocks = re.split(r"\n(?=[A-Za-z0-9])", text.split("\n", 2)[2])
    assert blocks and all("--hash=sha256:" in b for b in blocks if "==" in b)


def test_the_direct_dependencies_are_ranges_that_admit_the_locked_versions() -> None:
    import tomllib

    from packaging.requirements import Requirement

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    locked = locked_versions()
    for text in project["dependencies"] + project["optional-dependencies"]["test"]:
        req = Requirement(text)
        assert not any(s.operator == "==" for s in req.specifier), f"{text}: a range, not a pin"
        assert req.specifier.contains(locked[req.name.lower()]), text


def test_the_conda_route_installs_the_same_lock() -> None:
    env = yaml.safe_load((ROOT / "workflow/envs/sphcore.yaml").read_text())
    deps = env["dependencies"]
    assert "python=3.11" in deps and "pango" in deps
    pip = next(d["pip"] for d in deps if isinstance(d, dict))
    assert pip == ["-r ../../requirements.lock"]
    assert (ROOT / "workflow/envs" / "../../requirements.lock").resolve().exists()


def test_licence_citation_and_changelog_are_there_and_well_formed() -> None:
    import tomllib

    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == {"text": "MIT"}
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["license"] == "MIT"
    assert cff["version"] == project["version"]
    titles = [r["title"] for r in cff["references"]]
    assert "Regular or random: a discussion on SPH initial particle distribution" in titles
    dates = re.findall(r"^## (\d{4}-\d{2}-\d{2})$", (ROOT / "CHANGELOG.md").read_text(), re.M)
    assert len(dates) >= 3 and dates == sorted(dates, reverse=True)
    assert all(date.fromisoformat(d) <= date.today() for d in dates)


def test_the_catalog_description_is_there() -> None:
    cat = yaml.safe_load((ROOT / ".snakemake-workflow-catalog.yml").read_text())
    assert cat["usage"]["software-stack-deployment"]["conda"] is True
    assert (ROOT / "config" / "README.md").exists()


def test_config_readme_is_written_from_the_current_schema() -> None:
    from sphcore.study.config_doc import README, config_readme

    assert README.read_text() == config_readme(), (
        "config/README.md is stale: python -m sphcore.study.config_doc rewrites it")
    schema = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    text = README.read_text()
    for section, spec in schema["properties"].items():  # every key of the schema is on it
        for key in spec.get("properties", {}):
            assert f"`{section}.{key}" in text, f"{section}.{key}"


def test_pdf_support_says_why_there_is_none() -> None:
    from sphcore.present.report.pdf_support import pdf_unavailable

    assert "HTML report alone" in pdf_unavailable({"SPHCORE_PDF": "0"})
    assert pdf_unavailable({}) is None  # this machine has Pango (the report tests need it)


def test_every_caption_is_valid_restructuredtext() -> None:
    # Snakemake's report renders the report() captions as reStructuredText: |x| is a
    # substitution there, so a caption with |u| would print an error into the report
    import io

    import docutils.core

    files = sorted((ROOT / "sphcore/present/captions").glob("*.rst")) + sorted(
        (ROOT / "workflow/report").glob("*.rst"))
    assert len(files) > 10
    for path in files:
        errors = io.StringIO()
        docutils.core.publish_string(path.read_text(), writer_name="null", settings_overrides={
            "warning_stream": errors, "report_level": 2})
        assert not errors.getvalue(), f"{path.name}: {errors.getvalue()}"
