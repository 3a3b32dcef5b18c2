"""Rule relax: settle a layout with every wall still; its final positions start the sheared
``_relaxed`` run. A diverged relaxation follows study.on_divergence like a run; a killed one
resumes from relax.checkpoint.h5 like a run (scripts/simulate.py)."""

import json

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.cavity.relax import relax_case
from sphcore.runtime.logs import step_logging
from sphcore.schemes import params_from_dict
from sphcore.study.config import case_from_params

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"relax {sm.wildcards.scheme}/{sm.wildcards.relaxed_case}"):
    cfg = sm.params.relaxation
    relax_case(case_from_params(sm.params.case),
               params_from_dict(json.loads(sm.params.scheme)), sm.output[0],
               ke_fraction=cfg["ke_fraction"], max_steps=cfg["max_steps"],
               min_steps=cfg["min_steps"], initial_file=sm.input[0], threads=sm.threads,
               on_divergence=sm.config["study"]["on_divergence"],
               checkpoint_every=sm.config["resources"]["checkpoint_every"], resume=True)
