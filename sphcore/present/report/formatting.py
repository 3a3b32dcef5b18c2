"""Report building blocks: number formatting, table cells and tables, embedded PNGs and their
printed size, best-value marks, and small tolerant readers of the study outputs."""

from __future__ import annotations

import base64
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sphcore.post.config import ID_COLUMNS as CASE_ID_COLUMNS
from sphcore.records import STATUS_COMPLETE

PathLike = str | os.PathLike[str]


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# A4 portrait text block (summary.css: 14 mm side margins) and the tallest printed figure
# that still leaves room for its caption on the page.
PRINT_WIDTH_MM = 182.0
PRINT_MAX_HEIGHT_MM = 200.0


# Which metric columns get a "best value" mark: the first rule whose key is a substring of the
# column name decides; "min" lower is better, "max" higher is better, "absmin" closest to zero
# (a drift may have either sign). Columns that match no rule are not marked.
BEST_RULES: dict[str, str] = {
    "error": "min",
    "noise": "min",
    "drift": "absmin",
}

# Columns that identify a case rather than measure it (never marked, never averaged).
# a table's identifying columns (post's case ids, the run's status and a twin's parent)
ID_COLUMNS = (*CASE_ID_COLUMNS, "status", "parent")

# Printed width of one character of table text [mm] at the report's table font size (7.5 pt
# DejaVu Sans: digits are 0.636 em, bold ones 0.696 em) and of a cell's padding and rules.
TABLE_CHAR_MM = 1.85
TABLE_CELL_PAD_MM = 2.2


def fmt(value: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits ("1.234e-5" style for very small or large
    magnitudes), integers as integers, NaN/None as an en dash, anything else as its text."""
    if value is None:
        return "–"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if math.isnan(x):
            return "–"
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
        if x == 0:
            return "0"
        if x.is_integer() and abs(x) < 1e6:
            return str(int(x))
        text = f"{x:.{digits}g}"
        if "e" in text:
            mant, exp = text.split("e")
            text = f"{mant}e{int(exp)}"
        return text
    if isinstance(value, list | tuple):
        return ", ".join(fmt(v, digits) for v in value)
    return str(value)


def _num(value: Any) -> float | None:
    """``value`` as a finite-or-not float, None when it is not a number."""
    if isinstance(value, bool | np.bool_) or value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def column_label(name: str) -> str:
    """Readable header for a metric column: '_over_U' -> '/U', underscores -> spaces."""
    label = name.replace("_over_spacing", " /Δ").replace("_over_U", " /U").replace("_over_L", " /L")
    return label.replace("_", " ")


def column_formatter(values: Iterable[Any], digits: int = 3) -> Callable[[Any], str]:
    """One notation for a whole table column: integers as integers; fixed-point with the
    decimals that give the smallest magnitude ``digits`` significant digits when every
    magnitude lies in [1e-3, 1e5) and they span less than three decades; otherwise
    scientific with ``digits - 1`` decimals of the mantissa for every entry ("1.23e-4").
    NaN is an en dash, booleans yes/no, text stays text."""
    nums = [float(v) for v in values if _num(v) is not None and not isinstance(v, str)
            and math.isfinite(float(v))]
    if nums and all(float(x).is_integer() and abs(x) < 1e6 for x in nums):
        return lambda v: fmt(int(v)) if _finite(v) else fmt(v)
    mags = [abs(x) for x in nums if x != 0]
    if not mags:
        return lambda v: fmt(v, digits)
    lo, hi = min(mags), max(mags)
    if lo >= 1e-3 and hi < 1e5 and hi / lo < 1e3:
        decimals = min(6, max(0, digits - 1 - math.floor(math.log10(lo))))

        def fixed(v: Any) -> str:
            if not _finite(v):
                return fmt(v)
            return f"{float(v):.{decimals}f}"
        return fixed

    def sci(v: Any) -> str:
        if not _finite(v):
            return fmt(v)
        if float(v) == 0:
            return "0"
        mant, exp = f"{float(v):.{max(digits - 1, 0)}e}".split("e")
        return f"{mant}e{int(exp)}"
    return sci


def _finite(v: Any) -> bool:
    x = _num(v)
    return x is not None and not isinstance(v, str) and math.isfinite(x)


def text_width_mm(texts: Iterable[str], header: str = "") -> float:
    """Estimated printed width of a table column [mm]: its longest cell, or the longest word
    of its header (headers wrap at spaces), at TABLE_CHAR_MM per character."""
    longest = max([len(t) for t in texts] + [max((len(w) for w in header.split()), default=0)])
    return longest * TABLE_CHAR_MM + TABLE_CELL_PAD_MM


def cell(text: Any, cls: str = "", title: str = "", digits: int = 4) -> dict[str, str]:
    """One table cell: formatted text, CSS class, tooltip."""
    numeric = _num(text) is not None and not isinstance(text, str)
    return {
        "text": fmt(text, digits),
        "cls": " ".join(c for c in (cls, "num" if numeric else "") if c),
        "title": title,
    }


def table(header: Sequence[str], rows: Iterable[Sequence[Any]], digits: int = 4,
          cls: str = "") -> dict[str, Any]:
    """A table for the template's ``table`` macro; a row item may already be a cell dict."""
    out_rows = []
    for row in rows:
        out_rows.append([c if isinstance(c, dict) else cell(c, digits=digits) for c in row])
    return {"header": list(header), "rows": out_rows, "cls": cls}


# Palette re-encodings made ahead by prepare_compact_pngs, by (path, size, mtime).
_COMPACT: dict[tuple[str, int, int], bytes] = {}


def _png_key(path: PathLike) -> tuple[str, int, int]:
    st = Path(path).stat()
    return str(Path(path).resolve()), st.st_size, st.st_mtime_ns


def prepare_compact_pngs(paths: Sequence[PathLike | None], workers: int = 1) -> None:
    """Re-encode the PNG files among ``paths`` as ``embed_png(compact=True)`` will, on
    ``workers`` threads (Pillow releases the GIL: two threads take half the time of one,
    measured on the report's figures), and keep the results for it; other paths are skipped."""
    from concurrent.futures import ThreadPoolExecutor

    todo = {}
    for path in paths:
        if path is not None and Path(path).is_file():
            data = Path(path).read_bytes()
            if data.startswith(PNG_SIGNATURE):
                todo[_png_key(path)] = data
    with ThreadPoolExecutor(max(1, int(workers))) as pool:
        _COMPACT.update(zip(todo, pool.map(_palette_png, todo.values()), strict=True))


def screen_pngs(context: Any) -> list[str]:
    """The ``screen_png`` paths of the figure entries anywhere in a report context."""
    if isinstance(context, Mapping):
        own = [context["screen_png"]] if "screen_png" in context else []
        return own + [p for v in context.values() for p in screen_pngs(v)]
    if isinstance(context, list | tuple):
        return [p for v in context for p in screen_pngs(v)]
    return []


def use_compact_pngs(context: Any) -> None:
    """Point every figure entry with a ``screen_png`` at its palette re-encoding (in place:
    the web page's images, after the PDF has been made with the originals)."""
    if isinstance(context, dict):
        if "screen_png" in context:
            context["src"] = embed_png(context["screen_png"], compact=True)
        for v in context.values():
            use_compact_pngs(v)
    elif isinstance(context, list | tuple):
        for v in context:
            use_compact_pngs(v)


def embed_png(path: PathLike, compact: bool = False) -> str:
    """``path`` as a base64 ``data:image/png`` URI; ValueError when it is not a PNG file.
    ``compact``: re-encode with a 256-colour palette when that is smaller (plots have few
    colours; a third of the bytes, the look unchanged), keeping the HTML report small."""
    data = _COMPACT.get(_png_key(path)) if compact else None  # made ahead: a PNG already
    if data is None:
        data = Path(path).read_bytes()
        if not data.startswith(PNG_SIGNATURE):
            raise ValueError(f"{path} is not a PNG file")
        if compact:
            data = _palette_png(data)
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _palette_png(data: bytes) -> bytes:
    import io

    from PIL import Image

    try:
        with Image.open(io.BytesIO(data)) as im:
            rgb = im.convert("RGB") if im.mode != "RGB" else im.copy()
        small = rgb.quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                             dither=Image.Dither.NONE)
        out = io.BytesIO()
        small.save(out, format="PNG", optimize=True)
    except (OSError, ValueError):
        return data
    return out.getvalue() if out.tell() < len(data) else data


def png_size(path: PathLike) -> tuple[int, int]:
    """(width, height) in pixels from a PNG file's IHDR chunk."""
    with open(path, "rb") as f:
        head = f.read(24)
    if not head.startswith(PNG_SIGNATURE) or head[12:16] != b"IHDR":
        raise ValueError(f"{path} is not a PNG file")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def print_width(size: tuple[int, int], page_width_mm: float = PRINT_WIDTH_MM,
                max_height_mm: float = PRINT_MAX_HEIGHT_MM) -> float:
    """Printed width of a figure in % of the text width: full width unless that would make it
    taller than ``max_height_mm`` (the aspect ratio is kept either way)."""
    w, h = size
    if w <= 0 or h <= 0:
        return 100.0
    return round(min(100.0, 100.0 * max_height_mm * w / (h * page_width_mm)), 1)


def _read_csv(path: PathLike | None, what: str, notes: list[str]) -> pd.DataFrame | None:
    if path is None:
        notes.append(f"No {what} was given.")
        return None
    path = Path(path)
    if not path.exists():
        notes.append(f"{what.capitalize()} {path} is missing.")
        return None
    try:
        return pd.read_csv(path)
    except pd.errors.EmptyDataError:
        notes.append(f"{what.capitalize()} {path} is empty.")
        return pd.DataFrame()
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        notes.append(f"{what.capitalize()} {path} could not be read ({exc}).")
        return None


def numeric_columns(df: pd.DataFrame) -> list[str]:
    """Metric columns: numeric (not bool) and not an identifying column."""
    return [
        c for c in df.columns
        if c not in ID_COLUMNS
        and pd.api.types.is_numeric_dtype(df[c])
        and not pd.api.types.is_bool_dtype(df[c])
    ]


def best_rule(column: str, rules: Mapping[str, str]) -> str | None:
    """The rule ('min', 'max', 'absmin') for ``column``, None when no key matches."""
    for key, rule in rules.items():
        if key in column:
            return rule
    return None


def best_index(values: pd.Series, rule: str) -> list[Any]:
    """Index labels of the best finite value(s) of ``values`` under ``rule`` (ties all win)."""
    v = pd.to_numeric(values, errors="coerce")
    v = v[np.isfinite(v)]
    if v.empty:
        return []
    key = {"min": v, "max": -v, "absmin": v.abs()}.get(rule)
    if key is None:
        raise ValueError(f"best-value rule must be 'min', 'max' or 'absmin', got {rule!r}")
    return list(key.index[key == key.min()])


def _status_ok(df: pd.DataFrame) -> pd.Series:
    if "status" not in df:
        return pd.Series(True, index=df.index)
    return df["status"].astype(str) == STATUS_COMPLETE


def _block(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    value = config.get(name) or {}
    return dict(value) if isinstance(value, Mapping) else {}
