"""Atomic outputs: a file at its final path is always whole."""

from __future__ import annotations

from pathlib import Path

import pytest

from sphcore.io import atomic_output, write_atomically


def test_failed_write_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "out" / "stokes.h5"

    def failing(tmp: Path) -> None:
        tmp.write_text("half")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        write_atomically(target, failing)
    assert list((tmp_path / "out").iterdir()) == []


def test_completed_write_replaces_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "table.csv"
    target.write_text("old")
    with atomic_output(target) as tmp:
        assert tmp.parent == target.parent and tmp != target
        tmp.write_text("new")
        assert target.read_text() == "old"  # untouched until the block completes
    assert target.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]
