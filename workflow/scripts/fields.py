"""Rule fields: one case's SPH fields on the grid and the centrelines against the reference
-> fields.h5, profiles.csv, metrics.json (docs/postprocessing.md defines every number)."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.io import DamagedFile, quarantine, read_run
from sphcore.logs import step_logging
from sphcore.post.config import PostConfig
from sphcore.post.fields import process_case
from sphcore.reference import load_reference

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"fields {sm.wildcards.scheme}/{sm.wildcards.case}") as log:
    config = PostConfig.from_dict(dict(sm.params.post))
    try:
        run = read_run(sm.input.run)
    except DamagedFile as err:
        # move it aside: its simulate job is then planned again, the DAG never looks complete
        aside = quarantine(sm.input.run)
        raise DamagedFile(f"{err}. Moved it to {aside}; `snakemake -j2 all` reruns the case.") \
            from None
    reference = load_reference(sm.input.reference)
    metrics = process_case(run, reference.velocity, config, sm.output.fields,
                           sm.output.profiles, sm.output.metrics, sm.output.series)
    log.info("%s: rms e_abs = %.4g U, centreline noise = %.4g U (%s)", metrics["case_id"],
             metrics["rms_abs_error_over_U"], metrics["profile_noise_over_U"],
             metrics["status"])
