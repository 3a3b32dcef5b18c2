"""Rule fields: one case's SPH fields on the grid and the centrelines against the reference
-> fields.h5, profiles.csv, metrics.json (docs/postprocessing.md defines every number)."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.files.runs import read_run_or_quarantine
from sphcore.post.config import PostConfig
from sphcore.post.fields import process_case
from sphcore.reference import load_reference
from sphcore.runtime.logs import step_logging

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"fields {sm.wildcards.scheme}/{sm.wildcards.case}") as log:
    config = PostConfig.from_dict(dict(sm.params.post))
    # a damaged run file is moved aside: its simulate job is then planned again
    run = read_run_or_quarantine(sm.input.run)
    reference = load_reference(sm.input.reference)
    metrics = process_case(run, reference.velocity, config, sm.output.fields,
                           sm.output.profiles, sm.output.metrics, sm.output.series)
    log.info("%s: rms e_abs = %.4g U, centreline noise = %.4g U (%s)", metrics["case_id"],
             metrics["rms_abs_error_over_U"], metrics["profile_noise_over_U"],
             metrics["status"])
