# Helpers only, no rules: config validation, the case table and path functions.

import json
import re
from pathlib import Path

from sphcore.figures import FIGURE_NAMES
from sphcore.io import SOLVER_MODULES, source_hash
from sphcore.study import ConfigError, case_spec, case_table, scheme_params, validate_config

try:
    validate_config(config, Path(workflow.basedir) / "workflow/schemas/config.schema.yaml")
except ConfigError as err:
    raise WorkflowError(str(err)) from None

CASES = case_table(config)
ALL_CASES = list(CASES.index)
RELAXED_CASES = [c for c in ALL_CASES if CASES.loc[c, "relaxed"]]
BASE_CASES = [c for c in ALL_CASES if not CASES.loc[c, "relaxed"]]
SCHEME = scheme_params(config)
# Code versions as params: editing the solver (or the reference module) reruns what it made.
SOLVER_HASH = source_hash(SOLVER_MODULES)
REFERENCE_HASH = source_hash(("reference",))


def _alternation(ids):
    return "|".join(re.escape(i) for i in sorted(ids, key=len, reverse=True)) or "(?!)"


wildcard_constraints:
    case=_alternation(ALL_CASES),
    base=_alternation(BASE_CASES),
    relaxed_case=_alternation(RELAXED_CASES),


def run_file(case):
    return f"results/runs/{case}/run.h5"


def initial_file(case):
    return f"results/runs/{case}/initial.h5"


def relax_file(case):
    return f"results/runs/{case}/relax.h5"


def get_start_file(wildcards):
    """A plain case starts from its own layout, a relaxed twin from its relaxation."""
    if CASES.loc[wildcards.case, "relaxed"]:
        return relax_file(wildcards.case)
    return initial_file(wildcards.case)


def get_case_params(case):
    """Only what decides this case's layout, so that e.g. the jitter reruns only pseudorandom
    cases."""
    row = CASES.loc[case]
    spec = case_spec(config, row)
    out = {"distribution": spec.distribution, "n": spec.n, "with_seed": bool(row["with_seed"])}
    if spec.distribution != "regular":
        out["seed"] = spec.seed
    if spec.distribution == "pseudorandom":
        out["jitter"] = spec.jitter
        out["boundary"] = spec.boundary
    return out


def get_scheme_json():
    return SCHEME.to_json()


# The parameters an initial layout depends on: positions, masses, walls, h, e0 (not dt, XSPH, ...)
LAYOUT_KEYS = ("length", "lid_speed", "rho0", "h_factor", "e0")


def get_layout_json():
    return json.dumps({k: getattr(SCHEME, k) for k in LAYOUT_KEYS}, sort_keys=True)


FIGURES = list(FIGURE_NAMES)  # results/figures/{name}.png and .pdf

# the software of every rule for --use-conda (by default the active environment runs the jobs)
ENV = "../envs/sphcore.yaml"

REFERENCE_FILES = [
    "results/reference/stokes.h5",
    "results/reference/centreline_u.csv",
    "results/reference/centreline_v.csv",
    "results/reference/summary.json",
]


TABLES = [
    "results/tables/metrics.csv",
    "results/tables/metrics_summary.csv",
    "results/tables/profiles.csv",
    "results/tables/claims.csv",
]


def get_final_targets():
    """Everything `all` builds: the report pulls in runs, reference, tables and figures."""
    return (
        [run_file(c) for c in ALL_CASES]
        + REFERENCE_FILES
        + TABLES
        + [f"results/figures/{fig}.{ext}" for fig in FIGURES for ext in ("png", "pdf")]
        + ["results/report/summary.html", "results/report/summary.pdf"]
    )
