"""Rule initial: write a case's initial layout (fluid + walls) as a zero-step run file.

Only the layout parameters reach this rule (common.smk: LAYOUT_KEYS); the others keep their
defaults in the file's ``params`` attribute and play no part in it.
"""

import json

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.cavity.case import write_initial
from sphcore.runtime.logs import step_logging
from sphcore.schemes import params_from_dict
from sphcore.study.config import case_from_params

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"initial {sm.wildcards.scheme}/{sm.wildcards.base}") as log:
    params = params_from_dict(json.loads(sm.params.layout))
    write_initial(case_from_params(sm.params.case), params, sm.output[0])
    log.info("wrote %s", sm.output[0])
