# Helpers only, no rules: config validation, the case table and path functions.

import json
import re
import sys
from pathlib import Path

from sphcore.present.names import CAPTION_DIR as CAPTIONS_DIR
from sphcore.present.names import FIGURE_NAMES
from sphcore.present.report.pdf_support import pdf_unavailable
from sphcore.study.sensitivity import VARIANTS as SENSITIVITY_VARIANTS
from sphcore.study.sensitivity import variant_params
from sphcore.sources import SOLVER_MODULES, asset_hash, source_hash
from sphcore.study.config import (
    ConfigError,
    canonical,
    case_spec,
    case_table,
    load_yaml_strict,
    scheme_params,
    validate_config,
)
from sphcore.study.regimes import regime_params, regimes, several

for _path in workflow.configfiles:  # PyYAML keeps the last of two equal keys: refuse them
    try:
        load_yaml_strict(LAUNCH_DIR / _path)
    except ConfigError as err:
        raise WorkflowError(str(err)) from None
try:
    validate_config(config, Path(workflow.basedir) / "workflow/schemas/config.schema.yaml")
except ConfigError as err:
    raise WorkflowError(str(err)) from None

# which files the configuration came from: provenance for the report, deliberately not a param
# (an identical copy given with --configfile must not rerun anything)
config["_config_files"] = [str(LAUNCH_DIR / path) for path in workflow.configfiles]
CASES = case_table(config)  # indexed by "{scheme}/{case}"
SCHEMES = list(config["study"]["schemes"])
ALL_KEYS = list(CASES.index)
RELAXED_KEYS = [k for k in ALL_KEYS if CASES.loc[k, "relaxed"]]
CASE_IDS = sorted(set(CASES["case_id"]))
# Regimes (Re, end time): one is the study as configured, its paths today's; with several, each
# regime's reference, figures and report go below a folder of its name (RD), case ids start
# with it, and the tables carry a regime column.
REGIMES = {r.name: r for r in regimes(config)}
REGIME_NAMES = list(REGIMES)
SEVERAL_REGIMES = several(config)
RD = "{regime}/" if SEVERAL_REGIMES else ""
# Code versions as params: editing the solver (or the reference module) reruns what it made.
SOLVER_HASH = source_hash(SOLVER_MODULES)
REFERENCE_HASH = source_hash(("reference",))
# the report's template, stylesheet and captions: not Python, so not in any source hash
REPORT_ASSETS_HASH = asset_hash()


def _alternation(ids):
    return "|".join(re.escape(i) for i in sorted(ids, key=len, reverse=True)) or "(?!)"


wildcard_constraints:
    scheme=_alternation(SCHEMES),
    regime=_alternation(REGIME_NAMES),
    case=_alternation(CASE_IDS),
    base=_alternation(sorted(set(CASES.loc[CASES["start"] == "layout", "case_id"]))),
    relaxed_case=_alternation(sorted(set(CASES.loc[CASES["start"] == "relaxed", "case_id"]))),
    packed_case=_alternation(sorted(set(CASES.loc[CASES["start"] == "packed", "case_id"]))),


def size_first(name="case", chain=0.0):
    """A rule's priority: the resolution n of the job's case (``chain`` more for a relaxation or
    packing, whose run follows it), so that the longest runs start first and the short jobs
    fill the end of the study instead of a long run finishing alone. Replaying logged -j2
    studies with their measured job times: 0.5-4 % shorter than the scheduler's own order."""

    def priority(wildcards):
        return int(CASES.loc[f"{wildcards.scheme}/{getattr(wildcards, name)}", "n"]) + chain

    return priority


# Priorities of the jobs around the runs, all above every run's (its n, whatever n the study
# takes): the reference solve first, since every fields job waits for it; the tables, figures
# and report, the study's closing chain, as soon as they can start; each run's fields and
# animation as soon as the run is done. Left at 0 (the other jobs' level) the reference ran
# after every run and alone, with the fields waiting for it (9 of a -j2 study's last 70 s);
# replaying that study's job times in this order ends it at the bound that its job-seconds
# set, whichever order the scheduler breaks ties in.
ABOVE_RUNS = int(CASES["n"].max()) + 1
PRIORITY_REFERENCE = ABOVE_RUNS + 40
PRIORITY_CLOSING = ABOVE_RUNS + 30
PRIORITY_HEADLINE = ABOVE_RUNS + 29  # closing chain, after the figures (three times longer)
PRIORITY_FIELDS = ABOVE_RUNS + 20
PRIORITY_ANIMATION = ABOVE_RUNS + 10


def sph_runtime(wildcards, attempt):
    """Wall time [min] asked of a cluster for an SPH job: resources.runtime_min_per_run, times
    the attempt (a retry after a time limit resumes from its checkpoint and has room to end)."""
    return attempt * config["resources"]["runtime_min_per_run"]


def case_dir(key):
    """results/runs/{scheme}/{case} of a case-table key "{scheme}/{case}"."""
    return f"results/runs/{key}"


def run_file(key):
    return f"{case_dir(key)}/run.h5"


def view_file(key):
    """The run's ParaView view (rule paraview), beside its run file."""
    return f"{case_dir(key)}/run.xdmf"


def initial_file(key):
    return f"{case_dir(key)}/initial.h5"


def relax_file(key):
    return f"{case_dir(key)}/relax.h5"


def keys_of(scheme, regime=None):
    """The case keys of a scheme (in one regime, or in all for None)."""
    return [
        k
        for k in ALL_KEYS
        if CASES.loc[k, "scheme"] == scheme and (regime is None or CASES.loc[k, "regime"] == regime)
    ]


def regime_of(wildcards):
    """The regime a job is about: its {regime} wildcard, or the only one."""
    return getattr(wildcards, "regime", None) or REGIME_NAMES[0]


def regime_path(pattern, regime):
    """``pattern`` (with RD in it) for one regime."""
    return pattern.replace("{regime}", regime)


def reference_dir(regime):
    """The folder of a regime's reference: results/reference (one regime) or below it."""
    return f"results/reference/{regime}" if SEVERAL_REGIMES else "results/reference"


def case_key(wildcards):
    """The case-table key of a job about one case (any of the case wildcards)."""
    for name in ("case", "base", "relaxed_case", "packed_case"):
        if hasattr(wildcards, name):
            return f"{wildcards.scheme}/{getattr(wildcards, name)}"
    raise ValueError(f"no case wildcard in {dict(wildcards)}")


def get_case_reference(wildcards):
    """The reference file of a case's regime."""
    return f"{reference_dir(CASES.loc[case_key(wildcards), 'regime'])}/stokes.h5"


def packed_file(key):
    return f"{case_dir(key)}/packed.h5"


def get_start_file(wildcards):
    """A plain case starts from its own layout, a relaxed or packed twin from its
    preparation."""
    key = f"{wildcards.scheme}/{wildcards.case}"
    start = CASES.loc[key, "start"]
    return {"relaxed": relax_file, "packed": packed_file}.get(start, initial_file)(key)


def get_parent_initial(wildcards):
    """The initial layout a relaxed or packed twin is prepared from (its parent's)."""
    case = getattr(wildcards, "relaxed_case", None) or wildcards.packed_case
    row = CASES.loc[f"{wildcards.scheme}/{case}"]
    return initial_file(f"{row['scheme']}/{row['parent']}")


def get_case_params(wildcards, name="case"):
    """Only what decides this case's layout, so that e.g. the jitter reruns only pseudorandom
    cases."""
    row = CASES.loc[f"{wildcards.scheme}/{getattr(wildcards, name)}"]
    spec = case_spec(config, row)
    out = {
        "case_id": spec.case_id,
        "distribution": spec.distribution,
        "n": spec.n,
        "start": spec.start,
    }
    if spec.distribution != "regular":
        out["seed"] = spec.seed
    if spec.distribution == "pseudorandom":
        out["jitter"] = spec.jitter
        out["boundary"] = spec.boundary
    return canonical(out)


def get_scheme_json(wildcards):
    """The scheme's parameters in the case's regime as canonical JSON (sorted keys): a params
    value (in a study of one regime, the scheme's configured parameters)."""
    regime = REGIMES[CASES.loc[case_key(wildcards), "regime"]]
    return regime_params(config, wildcards.scheme, regime).to_json()


# The parameters an initial layout depends on: positions, masses, walls, h, e0 (not dt, XSPH, ...)
LAYOUT_KEYS = ("length", "lid_speed", "rho0", "h_factor", "e0", "scheme")


def get_layout_json(wildcards):
    values = scheme_params(config, wildcards.scheme).to_dict()
    return json.dumps({k: values[k] for k in LAYOUT_KEYS if k in values}, sort_keys=True)


FIGURES = list(FIGURE_NAMES)  # results/figures/{scheme}/{name}.png and .pdf, per scheme
HEADLINE_FIGURES = ["fig_schemes", "fig_over_time"]  # results/figures/{name}.png: both schemes

# the software of every rule for --use-conda (by default the active environment runs the jobs)
ENV = "../envs/sphcore.yaml"

REFERENCE_NAMES = ["stokes.h5", "centreline_u.csv", "centreline_v.csv", "summary.json"]
REFERENCE_FILES = [f"{reference_dir(r)}/{name}" for r in REGIME_NAMES for name in REFERENCE_NAMES]


TABLES = [
    "results/tables/metrics.csv",
    "results/tables/metrics_summary.csv",
    "results/tables/profiles.csv",
    "results/tables/claims.csv",
    "results/tables/claim_parts.csv",
    "results/tables/claims_over_time.csv",
    "results/tables/metrics_over_time.csv",
]


# particle animations (GIF per run) and their frame strips (PNG per scheme) for the report
ANIMATIONS = (
    [f"results/animations/{k}.gif" for k in ALL_KEYS]
    + [
        regime_path(f"results/figures/{RD}{scheme}/particles_strip.png", r)
        for r in REGIME_NAMES
        for scheme in SCHEMES
    ]
    if config["postprocessing"]["animations"]
    else []
)
# with several regimes: their comparison (table, figure) and the report that opens on it
REGIME_OUTPUTS = (
    [
        "results/tables/regimes.csv",
        "results/figures/fig_regimes.png",
        "results/figures/fig_regimes.pdf",
    ]
    if SEVERAL_REGIMES
    else []
)


# the PDF report needs the system's Pango; without it the report is the HTML alone, said once
NO_PDF = pdf_unavailable()
if NO_PDF:
    print(f"sphcore: no PDF report: {NO_PDF}; the HTML report is made.", file=sys.stderr)
REPORT_FORMATS = ("html",) if NO_PDF else ("html", "pdf")


def get_final_targets():
    """Everything `all` builds: the report pulls in runs, reference, tables and figures."""
    return (
        [run_file(k) for k in ALL_KEYS]
        + [view_file(k) for k in ALL_KEYS]
        + REFERENCE_FILES
        + TABLES
        + [
            regime_path(f"results/figures/{RD}{scheme}/{fig}.{ext}", r)
            for r in REGIME_NAMES
            for scheme in SCHEMES
            for fig in FIGURES
            for ext in ("png", "pdf")
        ]
        + [
            regime_path(f"results/figures/{RD}{fig}.{ext}", r)
            for r in REGIME_NAMES
            for fig in HEADLINE_FIGURES
            for ext in ("png", "pdf")
        ]
        + ["results/tables/layout_quality.csv", "results/figures/fig_layout_quality.png"]
        + ANIMATIONS
        + [
            regime_path(f"results/report/{RD}summary.{ext}", r)
            for r in REGIME_NAMES
            for ext in REPORT_FORMATS
        ]
        + REGIME_OUTPUTS
        + ([f"results/report/summary.{ext}" for ext in REPORT_FORMATS] if SEVERAL_REGIMES else [])
    )


def layout_files():
    """Every initial layout of the study: each case's own, each relaxation's and packing's
    final positions (the start of the _relaxed / _packed run)."""
    out = []
    for k in ALL_KEYS:
        start = CASES.loc[k, "start"]
        out.append({"layout": initial_file, "relaxed": relax_file, "packed": packed_file}[start](k))
    return out


def get_variant_json(wildcards):
    base = scheme_params(config, wildcards.scheme)
    n = int(CASES.loc[f"{wildcards.scheme}/{wildcards.case}", "n"])
    return variant_params(base, wildcards.variant, n).to_json()


# the report's animations (HTML) and frame strips (PDF) of one regime: the three layouts at
# 60^2 (or the finest n when 60 is not studied), first seed
REPORT_STRIP_N = 60 if 60 in config["study"]["resolutions"] else max(config["study"]["resolutions"])


def report_animations(wildcards):
    return (
        [
            f"results/animations/{k}.gif"
            for k in ALL_KEYS
            if CASES.loc[k, "n"] == REPORT_STRIP_N
            and CASES.loc[k, "start"] == "layout"
            and CASES.loc[k, "seed"] == config["study"]["seeds"][0]
            and CASES.loc[k, "regime"] == regime_of(wildcards)
        ]
        if config["postprocessing"]["animations"]
        else []
    )


def report_strips(wildcards):
    return (
        [
            regime_path(f"results/figures/{RD}{scheme}/particles_strip.png", regime_of(wildcards))
            for scheme in SCHEMES
        ]
        if config["postprocessing"]["animations"]
        else []
    )
