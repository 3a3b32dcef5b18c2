"""Tables and small files of the post step: the tidy profile table, atomic CSV and JSON writers
and the reader that concatenates the per-case profiles.

The ``fields`` step writes its CSV files without pandas (``write_columns_csv``): importing
pandas took a quarter of that step's time."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sphcore.files.runs import atomic_output
from sphcore.post.case_fields import CaseFields
from sphcore.post.config import ID_COLUMNS, PROFILE_COLUMNS

if TYPE_CHECKING:
    import pandas as pd



def profile_columns(fields: CaseFields) -> dict[str, list[Any]]:
    """Tidy centreline table of one case as columns ``PROFILE_COLUMNS`` (one row per line,
    source and coordinate; sources interpolated, particle, reference)."""
    cols: dict[str, list[Any]] = {k: [] for k in PROFILE_COLUMNS}
    for line, prof in fields.profiles.items():
        for source, coord, value in (
            ("interpolated", prof.coordinate, prof.interpolated),
            ("particle", prof.band.coordinate, prof.band.value),
            ("reference", prof.coordinate, prof.reference),
        ):
            size = len(coord)
            for k in ID_COLUMNS:
                cols[k] += [fields.meta[k]] * size
            cols["line"] += [line] * size
            cols["coordinate_over_L"] += list(np.asarray(coord, dtype=float))
            cols["value_over_U"] += list(np.asarray(value, dtype=float))
            cols["source"] += [source] * size
    return cols


def profile_frame(fields: CaseFields) -> pd.DataFrame:
    """``profile_columns`` as a DataFrame."""
    import pandas as pd

    return pd.DataFrame(profile_columns(fields))


def rows_to_columns(rows: Sequence[Mapping[str, Any]]) -> dict[str, list[Any]]:
    """Rows (mappings) as columns in first-seen key order; a key a row lacks is missing there."""
    names = list(dict.fromkeys(k for row in rows for k in row))
    return {k: [row.get(k) for row in rows] for k in names}


def table_bool(value: Any) -> bool:
    """A table's boolean cell (True, "True", 1, "1", "yes") as a bool; NaN and the rest are
    False."""
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1", "yes")
    try:
        return bool(value) and not (isinstance(value, float) and math.isnan(value))
    except (TypeError, ValueError):
        return False


def _missing(value: Any) -> bool:
    return value is None or (isinstance(value, float | np.floating) and math.isnan(value))


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and \
        not isinstance(value, bool | np.bool_)


def _column_text(values: Sequence[Any]) -> list[str]:
    """One column's cells as pandas writes them: shortest round-trip floats, missing values
    empty, and a numeric column with any float or missing value written as floats throughout
    (pandas stores it as float64)."""
    present = [v for v in values if not _missing(v)]
    numeric = bool(present) and all(_is_number(v) for v in present)
    as_float = numeric and (len(present) < len(values)
                            or any(isinstance(v, float | np.floating) for v in present))
    out = []
    for v in values:
        if _missing(v):
            out.append("")
        elif as_float:
            out.append(repr(float(v)))
        elif isinstance(v, np.generic):
            out.append(str(v.item()))
        else:
            out.append(str(v))
    return out


def columns_csv_text(columns: Mapping[str, Sequence[Any]]) -> str:
    """The CSV text pandas' ``DataFrame(columns).to_csv(index=False)`` writes for these
    columns of equal length (numbers, bools, strings, missing values)."""
    lengths = {len(v) for v in columns.values()}
    if len(lengths) > 1:
        raise ValueError(f"columns of different lengths: {sorted(lengths)}")
    cells = [_column_text(list(v)) for v in columns.values()]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(list(columns))
    writer.writerows(zip(*cells, strict=True))
    return buf.getvalue()


def write_columns_csv(columns: Mapping[str, Sequence[Any]], path: str | Path) -> None:
    """Write columns as CSV atomically (temporary name, then rename), without pandas."""
    with atomic_output(path) as tmp:
        tmp.write_text(columns_csv_text(columns))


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
    import pandas as pd

    frames = [pd.read_csv(p) for p in paths]
    if not frames:
        return pd.DataFrame(columns=list(PROFILE_COLUMNS))
    df = pd.concat(frames, ignore_index=True)
    df["relaxed"] = df["relaxed"].astype(bool)
    return df


def one_regime(table: pd.DataFrame, regime: str | None) -> pd.DataFrame:
    """The rows of one regime without the regime columns (a study of several regimes; the
    figures and each regime's report read a table as in a study of one), or ``table`` as it
    is when it has no regime column or ``regime`` is None."""
    if regime is None or "regime" not in table:
        return table
    mine = table[table["regime"] == regime]
    return mine.drop(columns=[c for c in ("regime", "reynolds") if c in mine]).reset_index(
        drop=True)
