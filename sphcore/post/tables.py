"""Tables and small files of the post step: the tidy profile table, atomic CSV and JSON writers
and the reader that concatenates the per-case profiles."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ..io import atomic_output
from .config import ID_COLUMNS, PROFILE_COLUMNS

if TYPE_CHECKING:
    from .fields import CaseFields


def profile_frame(fields: CaseFields) -> pd.DataFrame:
    """Tidy centreline table of one case (columns ``PROFILE_COLUMNS``)."""
    ids = {k: fields.meta[k] for k in ID_COLUMNS}
    parts = []
    for line, prof in fields.profiles.items():
        for source, coord, value in (
            ("interpolated", prof.coordinate, prof.interpolated),
            ("particle", prof.band.coordinate, prof.band.value),
            ("reference", prof.coordinate, prof.reference),
        ):
            parts.append(pd.DataFrame({"line": line, "coordinate_over_L": coord,
                                       "value_over_U": value, "source": source}))
    df = pd.concat(parts, ignore_index=True)
    for k, v in reversed(ids.items()):
        df.insert(0, k, v)
    return df[list(PROFILE_COLUMNS)]


def write_csv(df: pd.DataFrame, path: str | Path) -> None:
    """Write a CSV atomically (temporary name, then rename)."""
    with atomic_output(path) as tmp:
        df.to_csv(tmp, index=False)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN; read back as NaN by read_metrics
    return value


def write_json(obj: Mapping[str, Any], path: str | Path) -> None:
    """Write a JSON file atomically; non-finite floats become null."""
    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(_jsonable(dict(obj)), indent=2, sort_keys=False) + "\n")


def read_profiles(paths: Iterable[str | Path]) -> pd.DataFrame:
    """Concatenate per-case profiles.csv files into one tidy table."""
    frames = [pd.read_csv(p) for p in paths]
    if not frames:
        return pd.DataFrame(columns=list(PROFILE_COLUMNS))
    df = pd.concat(frames, ignore_index=True)
    df["relaxed"] = df["relaxed"].astype(bool)
    return df
