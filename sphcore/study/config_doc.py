"""config/README.md, written from the config schema: every key of config.yaml with its type,
default and meaning, and how to run the workflow (the Snakemake workflow catalog's usage
page). ``python -m sphcore.study.config_doc`` rewrites it; a test fails when it is stale."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from sphcore.study.config import SCHEMA_PATH, load_schema

README = Path(__file__).resolve().parents[2] / "config" / "README.md"

INTRO = """# Configuration

`config.yaml` at the top of the repository configures the whole study; `snakemake -j2 all`
runs it, `--configfile FILE` layers another file on top (e.g. `config/ensemble.yaml`: ten seeds;
`config/regimes.yaml`: Re = 1 to 0.6 s and Re = 100 to 10 L/U) and `--config key=value` a
single value. Every key is checked against `workflow/schemas/config.schema.yaml` before any job
starts; a bad value stops Snakemake with one sentence naming the key. A key left out takes the
default below. SI units unless the description says otherwise.

This page is written from the schema (`python -m sphcore.study.config_doc`); do not edit it by
hand.
"""


def _type(spec: dict[str, Any], schema: dict[str, Any]) -> str:
    if "$ref" in spec:
        return _type(_resolve(spec["$ref"], schema), schema)
    if "oneOf" in spec:
        return " or ".join(_type(s, schema) for s in spec["oneOf"])
    if "enum" in spec:
        return "one of " + ", ".join(f"`{v}`" for v in spec["enum"])
    kind = spec.get("type", "")
    if isinstance(kind, list):
        kind = " or ".join(kind)
    if kind == "array" and "items" in spec:
        return f"list of {_type(spec['items'], schema)}"
    if "exclusiveMinimum" in spec or "minimum" in spec:
        low = spec.get("exclusiveMinimum", spec.get("minimum"))
        kind += f" {'>' if 'exclusiveMinimum' in spec else '>='} {low}"
    return kind or "mapping"


def _resolve(ref: str, schema: dict[str, Any]) -> dict[str, Any]:
    node: Any = schema
    for part in ref.lstrip("#/").split("/"):
        node = node[part]
    return node


def _cell(text: Any) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _rows(props: dict[str, Any], prefix: str, schema: dict[str, Any]) -> list[str]:
    rows = []
    for key, spec in props.items():
        name = f"{prefix}{key}"
        children = spec.get("properties")
        if children and spec.get("type") == "object" and "default" in spec and \
                spec["default"] == {} and not spec.get("description", "").strip():
            rows += _rows(children, f"{name}.", schema)
            continue
        default = json.dumps(spec["default"]) if "default" in spec else ""
        rows.append(f"| `{name}` | {_cell(_type(spec, schema))} | {_cell(default)} | "
                    f"{_cell(spec.get('description', ''))} |")
        if children and spec.get("type") == "object":
            rows += _rows(children, f"{name}.", schema)
        items = spec.get("items", {})
        if spec.get("type") == "array" and items.get("properties"):
            rows += _rows(items["properties"], f"{name}[].", schema)
    return rows


def config_readme(schema_path: str | Path = SCHEMA_PATH) -> str:
    """The text of config/README.md for the schema at ``schema_path``."""
    schema = load_schema(schema_path)
    out = [INTRO]
    for section, spec in schema["properties"].items():
        out.append(f"## `{section}`\n")
        if spec.get("description"):
            out.append(_cell(spec["description"]) + "\n")
        out.append("| key | type | default | meaning |")
        out.append("|---|---|---|---|")
        out += _rows(spec.get("properties", {}), f"{section}.", schema)
        out.append("")
    return "\n".join(out).rstrip() + "\n"


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else README
    target.write_text(config_readme())
    print(f"wrote {target}")
