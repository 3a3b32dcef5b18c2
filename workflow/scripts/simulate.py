"""Rule simulate: the sheared cavity run of one case (divergence policy: cavity.case.finish).

The policy and the checkpoint spacing are read from the config, not params, so switching them
reruns nothing that already finished. A job always resumes: run again after a kill, it
continues from its checkpoint (run.checkpoint.h5) and its log says "resumed from step N of M".
"""

import json

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.cavity.case import run_case
from sphcore.runtime.logs import step_logging
from sphcore.schemes import params_from_dict
from sphcore.study.config import case_from_params

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"simulate {sm.wildcards.scheme}/{sm.wildcards.case}"):
    run_case(case_from_params(sm.params.case), params_from_dict(json.loads(sm.params.scheme)),
             sm.output.run, snapshots=sm.params.snapshots,
             history_every=sm.params.history_every, threads=sm.threads, initial_file=sm.input[0],
             on_divergence=sm.config["study"]["on_divergence"],
             checkpoint_every=sm.config["resources"]["checkpoint_every"], resume=True)
