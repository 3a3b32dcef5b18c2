"""Rule fields: one case's SPH fields on the grid and the centrelines against the reference
-> fields.h5, profiles.csv, metrics.json (see sphcore.analysis for every definition)."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.analysis import PostConfig, process_case
from sphcore.io import read_run
from sphcore.logs import step_logging
from sphcore.reference import load_reference

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"fields {sm.wildcards.case}") as log:
    config = PostConfig.from_dict(dict(sm.params.post))
    run = read_run(sm.input.run)
    reference = load_reference(sm.input.reference)
    metrics = process_case(run, reference.velocity, config, sm.output.fields,
                           sm.output.profiles, sm.output.metrics)
    log.info("%s: rms e_abs = %.4g U, centreline noise = %.4g U (%s)", metrics["case_id"],
             metrics["rms_abs_error_over_U"], metrics["profile_noise_over_U"],
             metrics["status"])
