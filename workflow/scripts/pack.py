"""Rule pack: a packed start (residual descent on the kernel-gradient sum with the scheme's
kernel and walls) from its parent's random layout; its positions start the ``_packed`` run. A
killed descent resumes from packed.checkpoint.h5 (scripts/simulate.py)."""

import json

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.cavity.packing import pack_case
from sphcore.runtime.logs import step_logging
from sphcore.schemes import params_from_dict
from sphcore.study.config import case_from_params

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"pack {sm.wildcards.scheme}/{sm.wildcards.packed_case}"):
    cfg = sm.params.packing
    pack_case(case_from_params(sm.params.case), params_from_dict(json.loads(sm.params.scheme)),
              sm.input[0], sm.output[0], tolerance=cfg["tolerance"],
              max_iterations=cfg["max_iterations"], threads=sm.threads,
              checkpoint_every=sm.config["resources"]["checkpoint_every"], resume=True)
