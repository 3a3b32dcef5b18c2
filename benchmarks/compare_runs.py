"""Bit-for-bit comparison of run files made by two versions of the solver.

    python benchmarks/compare_runs.py BEFORE_DIR AFTER_DIR

Every ``*.h5`` run file of BEFORE_DIR is compared with the file of the same name in AFTER_DIR:
final/x, final/v, final/rho, final/p (and final/e where present), every snapshot and the
history. Prints one line per file, ``identical`` or the largest difference per dataset, and
exits with 1 when any file differs or is missing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import h5py
import numpy as np


def _datasets(group: h5py.Group, prefix: str = "") -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name, item in group.items():
        path = f"{prefix}{name}"
        if isinstance(item, h5py.Group):
            out.update(_datasets(item, path + "/"))
        elif path.split("/")[0] in ("final", "snapshots", "history"):
            out[path] = item[()]
    return out


def compare(before: Path, after: Path) -> tuple[list[str], int]:
    """The datasets that differ (with their largest absolute difference; empty if none) and
    how many were compared."""
    with h5py.File(before, "r") as fa, h5py.File(after, "r") as fb:
        a, b = _datasets(fa), _datasets(fb)
    problems = [f"{k}: missing after" for k in sorted(set(a) - set(b))]
    for key in sorted(set(a) & set(b)):
        x, y = a[key], b[key]
        if x.shape != y.shape:
            problems.append(f"{key}: shape {x.shape} -> {y.shape}")
        elif not np.array_equal(x, y, equal_nan=x.dtype.kind == "f"):
            diff = np.nanmax(np.abs(x.astype(float) - y.astype(float)))
            problems.append(f"{key}: max |difference| {diff:.3g}")
    return problems, len(set(a) & set(b))


def main() -> int:
    before, after = (Path(p) for p in sys.argv[1:3])
    failed = False
    for path in sorted(before.glob("*.h5")):
        other = after / path.name
        problems, count = compare(path, other) if other.exists() else (["missing after"], 0)
        failed |= bool(problems)
        print(f"{path.name}: " + (f"identical ({count} datasets)" if not problems
                                  else "; ".join(problems)))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
