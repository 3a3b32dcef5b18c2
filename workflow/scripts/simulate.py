"""Rule simulate: the sheared cavity run of one case.

A diverged run keeps its last good state as run.diverged.h5 next to the (absent) run.h5, so it
can be inspected while nothing downstream mistakes it for a finished run.
"""

import json
import os
from pathlib import Path

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.integrate import SimulationDiverged
from sphcore.logs import step_logging
from sphcore.params import SchemeParams
from sphcore.run import run_case
from sphcore.study import case_from_params

sm = snakemake  # noqa: F821 (injected by Snakemake)
out = Path(sm.output[0])
with step_logging(sm.log[0], f"simulate {sm.wildcards.case}"):
    case, with_seed = case_from_params(sm.params.case)
    try:
        run_case(case, SchemeParams.from_dict(json.loads(sm.params.scheme)), out,
                 snapshot_every=sm.params.snapshot_every, history_every=sm.params.history_every,
                 threads=sm.threads, initial_file=sm.input[0],
                 relaxed=sm.wildcards.case.endswith("_relaxed"), with_seed=with_seed)
    except SimulationDiverged:
        if out.exists():
            os.replace(out, out.with_name("run.diverged.h5"))
        raise
