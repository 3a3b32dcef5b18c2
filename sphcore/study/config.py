"""The study as data: config validation, the case table and each case's parameters.

No Snakemake imports: the workflow (workflow/rules/common.smk) and the tests call these.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

if TYPE_CHECKING:
    import pandas as pd

from sphcore.params import CaseSpec
from sphcore.schemes import SCHEME_NAMES, params_from_dict
from sphcore.study.regimes import check_regimes, regimes
from sphcore.study.regimes import several as several_regimes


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


class _StrictLoader(yaml.SafeLoader):
    """YAML loader that rejects a key given twice in one mapping (PyYAML keeps the last)."""


def _strict_mapping(loader: _StrictLoader, node: yaml.MappingNode) -> dict:
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node)
        if key in seen:
            raise ConfigError(f"config key {key!r} is given twice in one block "
                              f"({node.start_mark.name}, lines {seen[key]} and "
                              f"{key_node.start_mark.line + 1}); keep one of them.")
        seen[key] = key_node.start_mark.line + 1
    return loader.construct_mapping(node, deep=True)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _strict_mapping)


# libyaml's safe loader where PyYAML was built with it: the config schema, which the command
# line reads for its help texts and validation reads for its rules, parses far faster than
# with PyYAML's pure-Python loader (docs/performance.md).
_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def load_schema(path: str | Path) -> Any:
    """Read the config schema (a YAML file of plain mappings, lists and scalars)."""
    return yaml.load(Path(path).read_text(), Loader=_SAFE_LOADER)  # noqa: S506 (safe)


def load_yaml_strict(path: str | Path) -> Any:
    """Read a YAML file, rejecting duplicate keys with an error naming the key, file and lines."""
    with open(path) as f:
        return yaml.load(f, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader subclass)


def _non_finite(value: Any, path: tuple = ()) -> tuple | None:
    """The key path of the first non-finite number in a nested config, or None."""
    if isinstance(value, float) and not math.isfinite(value):
        return path
    items = value.items() if isinstance(value, dict) else \
        enumerate(value) if isinstance(value, list) else ()
    for key, sub in items:
        found = _non_finite(sub, (*path, key))
        if found is not None:
            return found
    return None


_WHERE = "Fix it in config.yaml, or in the --config / --configfile value that sets it"


def validate_config(config: dict, schema_path: str | Path) -> dict:
    """Validate ``config`` against the schema, fill defaults in place and check cross-key rules.

    Raises ConfigError with one sentence naming the offending key and what to do.
    """
    # imported here: jobs that use this module only to read their case skip its slow import
    import jsonschema

    schema = load_schema(schema_path)
    bad = _non_finite(config)
    if bad is not None:
        raise ConfigError(f"config key {_key_path(bad)}: must be a finite number. {_WHERE}.")
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(e.absolute_path))
    if errors:
        err = errors[0]
        key = _key_path(err.absolute_path)
        if err.validator == "additionalProperties":
            known = sorted(err.schema.get("properties", {}))
            raise ConfigError(f"config key {key}: {err.message}; known keys here: {known}. "
                              f"{_WHERE}.")
        hint = ""
        if isinstance(err.instance, str) and _looks_numeric(err.instance):
            if "integer" in str(err.validator_value) or err.instance.isdigit():
                hint = f" It is text ({err.instance!r}): write the number without quotes."
            else:
                hint = (f" YAML reads {err.instance!r} as text: write it with a decimal point "
                        f"and a signed exponent, e.g. {_yaml_float(err.instance)}.")
        raise ConfigError(f"config key {key}: {err.message}.{hint} {_WHERE} (allowed values: "
                          "workflow/schemas/config.schema.yaml).")
    _fill_defaults(schema, config)
    study = config["study"]
    known = {f"{d}_{n}" for d in study["distributions"] for n in study["resolutions"]}
    for i, key in enumerate(config["relaxation"]["cases"]):
        if key not in known:
            raise ConfigError(f"config key relaxation.cases[{i}]: {key!r} is not a case of the "
                              f"study (distributions x resolutions: {sorted(known)}); add it to "
                              "the study or remove it from relaxation.cases.")
    for i, key in enumerate(config.get("packing", {}).get("cases", [])):
        if key not in known:
            raise ConfigError(f"config key packing.cases[{i}]: {key!r} is not a case of the "
                              f"study (distributions x resolutions: {sorted(known)}); add it to "
                              "the study or remove it from packing.cases.")
    relax = config["relaxation"]
    if relax["min_steps"] > relax["max_steps"]:
        raise ConfigError("config key relaxation.min_steps: must not exceed "
                          "relaxation.max_steps.")
    for scheme in SCHEME_NAMES:  # the parameter classes own the cross-key rules
        try:
            scheme_params(config, scheme)
        except (TypeError, ValueError) as err:
            named = re.match(r"parameter '(\w+)'", str(err))
            where = f"numerics.{scheme}" + (f".{named.group(1)}" if named else "")
            raise ConfigError(f"config key {where}: {err}. {_WHERE}.") from None
    try:
        check_regimes(config)
    except ValueError as err:
        raise ConfigError(f"{err}. {_WHERE}.") from None
    return config


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _yaml_float(text: str) -> str:
    mantissa, _, exponent = text.lower().partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    if exponent and exponent[0] not in "+-":
        exponent = "+" + exponent if not exponent.startswith("-") else exponent
    return mantissa + (f"e{exponent}" if exponent else "")


def scheme_params(config: dict, scheme: str) -> Any:
    """The parameters of ``scheme`` from the physics block and numerics.<scheme> (validated
    config); ``auto`` becomes None (the parameter classes resolve it per resolution)."""
    block = dict(config.get("numerics", {}).get(scheme, {}))
    values = {**config["physics"], **{k: (None if v == "auto" else v) for k, v in block.items()}}
    values["scheme"] = scheme
    return params_from_dict(values)


def case_table(config: dict) -> pd.DataFrame:
    """One row per run, indexed by ``{scheme}/{case_id}``: scheme, case_id, distribution, n,
    seed, start, relaxed, parent (the case id whose layout a relaxed twin starts from), regime
    (its name) and reynolds.

    Case ids follow ``{distribution}_{n}``, with ``_s{seed}`` for pseudorandom/random when
    several seeds are configured (the regular lattice has no randomness: one run), and
    ``_relaxed`` / ``_packed`` for the twins listed in relaxation.cases / packing.cases, and
    ``{regime}_`` in front when the study has several regimes; every scheme of study.schemes
    runs every case in every regime.
    """
    study = config["study"]
    seeds = list(study["seeds"])
    several = len(seeds) > 1
    relax = set(config["relaxation"]["cases"])
    packed = set(config.get("packing", {}).get("cases", []))
    prefixed = several_regimes(config)
    rows = []
    for regime in regimes(config):
        ids = dict(regime=regime.name, reynolds=regime.reynolds)
        for scheme in study["schemes"]:
            for dist in study["distributions"]:
                for n in study["resolutions"]:
                    for seed in ([seeds[0]] if dist == "regular" else seeds):
                        base = (f"{regime.name}_" if prefixed else "") + f"{dist}_{n}" + (
                            f"_s{seed}" if several and dist != "regular" else "")
                        common = dict(scheme=scheme, distribution=dist, n=int(n), seed=int(seed))
                        rows.append(dict(key=f"{scheme}/{base}", case_id=base, **common,
                                         start="layout", relaxed=False, parent=None, **ids))
                        for start, chosen in (("relaxed", relax), ("packed", packed)):
                            if f"{dist}_{n}" in chosen:
                                rows.append(dict(key=f"{scheme}/{base}_{start}",
                                                 case_id=f"{base}_{start}", **common,
                                                 start=start, relaxed=start == "relaxed",
                                                 parent=base, **ids))
    import pandas as pd  # here, not at module level: the CLI imports this module for its help

    return pd.DataFrame(rows).set_index("key", drop=False)


def case_spec(config: dict, row: Any) -> CaseSpec:
    """The CaseSpec of one case-table row, carrying the row's case id."""
    study = config["study"]
    return CaseSpec(row["distribution"], int(row["n"]), int(row["seed"]), study["jitter"],
                    study["boundary"], start=row["start"], case_id=row["case_id"])


def case_from_params(params: dict) -> CaseSpec:
    """The CaseSpec from the per-case ``params`` the workflow passes to a step."""
    return CaseSpec(params["distribution"], int(params["n"]), int(params.get("seed", 1)),
                    float(params.get("jitter", 0.3)), params.get("boundary", "reflect"),
                    start=params.get("start", "layout"), case_id=params["case_id"])


def canonical(value: Any) -> Any:
    """A params value in canonical form (mapping keys sorted, recursively), so that a config
    that only reorders keys reruns nothing (YAML already reads 1e-6 and 1.0e-6 alike)."""
    if isinstance(value, dict):
        return {str(k): canonical(value[k]) for k in sorted(value, key=str)}
    if isinstance(value, list | tuple):
        return [canonical(v) for v in value]
    return value


SCHEMA_PATH = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"


def parameter_descriptions(schema_path: str | Path = SCHEMA_PATH) -> dict[str, dict[str, str]]:
    """The schema's descriptions of the physics and per-scheme numerics keys:
    {"physics": {...}, <scheme name>: {...}} (empty where the schema is absent, as in
    a non-editable install without the workflow folder)."""
    path = Path(schema_path)
    out: dict[str, dict[str, str]] = {"physics": {}, **{s: {} for s in SCHEME_NAMES}}
    if not path.is_file():
        return out
    props = load_schema(path)["properties"]
    blocks = {"physics": props["physics"]["properties"],
              **{s: props["numerics"]["properties"][s]["properties"] for s in SCHEME_NAMES}}
    for block, keys in blocks.items():
        out[block] = {k: str(v.get("description", "")) for k, v in keys.items()}
    return out
