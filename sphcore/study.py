"""The study as data: config validation, the case table and each case's parameters.

No Snakemake imports: the workflow (workflow/rules/common.smk) and the tests call these.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import jsonschema
import pandas as pd
import yaml

from .params import CaseSpec, SchemeParams


class ConfigError(ValueError):
    """A config value that the study cannot run with; the message names the key."""


def _key_path(path: Any) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _fill_defaults(schema: dict, instance: Any) -> None:
    """Set every missing property that has a default, recursively (JSON Schema 'default')."""
    if not isinstance(instance, dict):
        return
    for key, sub in schema.get("properties", {}).items():
        if key not in instance and "default" in sub:
            instance[key] = copy.deepcopy(sub["default"])
        if key in instance:
            _fill_defaults(sub, instance[key])


def validate_config(config: dict, schema_path: str | Path) -> dict:
    """Validate ``config`` against the schema, fill defaults in place and check cross-key rules.

    Raises ConfigError with one sentence naming the offending key and what to do.
    """
    schema = yaml.safe_load(Path(schema_path).read_text())
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(e.absolute_path))
    if errors:
        err = errors[0]
        key = _key_path(err.absolute_path)
        if err.validator == "additionalProperties":
            known = sorted(err.schema.get("properties", {}))
            raise ConfigError(f"config key {key}: {err.message}; known keys here: {known}. "
                              "Fix the spelling in config.yaml.")
        raise ConfigError(f"config key {key}: {err.message}. Fix this value in config.yaml "
                          "(see workflow/schemas/config.schema.yaml for the allowed range).")
    _fill_defaults(schema, config)
    study = config["study"]
    known = {f"{d}_{n}" for d in study["distributions"] for n in study["resolutions"]}
    for i, key in enumerate(config["relaxation"]["cases"]):
        if key not in known:
            raise ConfigError(f"config key relaxation.cases[{i}]: {key!r} is not a case of the "
                              f"study (distributions x resolutions: {sorted(known)}); add it to "
                              "the study or remove it from relaxation.cases.")
    relax = config["relaxation"]
    if relax["min_steps"] > relax["max_steps"]:
        raise ConfigError("config key relaxation.min_steps: must not exceed "
                          "relaxation.max_steps.")
    num = config["numerics"]
    if num["wall_p1"] <= num["wall_p2"]:
        raise ConfigError("config key numerics.wall_p1: must exceed numerics.wall_p2 for a "
                          "repulsive wall force.")
    return config


def scheme_params(config: dict) -> SchemeParams:
    """SchemeParams from the physics and numerics blocks (validated config)."""
    known = set(SchemeParams.__dataclass_fields__)
    values = {k: v for block in ("physics", "numerics") for k, v in config[block].items()
              if k in known}
    return SchemeParams.from_dict(values)


def case_table(config: dict) -> pd.DataFrame:
    """One row per run, indexed by case id: distribution, n, seed, relaxed, parent, layout.

    Ids follow ``{distribution}_{n}``, with ``_s{seed}`` for pseudorandom/random when several
    seeds are configured (the regular lattice has no randomness: one run), and ``_relaxed`` for
    the pre-relaxed twins listed in relaxation.cases.
    """
    study = config["study"]
    seeds = list(study["seeds"])
    several = len(seeds) > 1
    relax = set(config["relaxation"]["cases"])
    rows = []
    for dist in study["distributions"]:
        for n in study["resolutions"]:
            for seed in ([seeds[0]] if dist == "regular" else seeds):
                with_seed = several and dist != "regular"
                base = f"{dist}_{n}" + (f"_s{seed}" if with_seed else "")
                rows.append(dict(case_id=base, distribution=dist, n=int(n), seed=int(seed),
                                 relaxed=False, parent=None, with_seed=with_seed))
                if f"{dist}_{n}" in relax:
                    rows.append(dict(case_id=f"{base}_relaxed", distribution=dist, n=int(n),
                                     seed=int(seed), relaxed=True, parent=base,
                                     with_seed=with_seed))
    return pd.DataFrame(rows).set_index("case_id", drop=False)


def case_spec(config: dict, row: Any) -> CaseSpec:
    """The CaseSpec of one case-table row."""
    study = config["study"]
    return CaseSpec(row["distribution"], int(row["n"]), int(row["seed"]), study["jitter"],
                    study["boundary"])


def case_from_params(params: dict) -> tuple[CaseSpec, bool]:
    """(CaseSpec, with_seed) from the per-case ``params`` the workflow passes to a step."""
    spec = CaseSpec(params["distribution"], int(params["n"]), int(params.get("seed", 1)),
                    float(params.get("jitter", 0.3)), params.get("boundary", "reflect"))
    return spec, bool(params.get("with_seed", False))
