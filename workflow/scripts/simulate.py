"""Rule simulate: the sheared cavity run of one case.

A diverged run (study.on_divergence = fail) keeps its last good state as run.diverged.h5 next
to the (absent) run.h5, so it can be inspected while nothing downstream mistakes it for a
finished run; with "record" the job succeeds and run.h5 carries status "diverged". The setting
is read from the config, not a param, so switching it reruns nothing that already finished.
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
with step_logging(sm.log[0], f"simulate {sm.wildcards.case}") as log:
    case, with_seed = case_from_params(sm.params.case)
    try:
        run_case(case, SchemeParams.from_dict(json.loads(sm.params.scheme)), out,
                 snapshot_every=sm.params.snapshot_every, history_every=sm.params.history_every,
                 threads=sm.threads, initial_file=sm.input[0],
                 relaxed=sm.wildcards.case.endswith("_relaxed"), with_seed=with_seed)
    except SimulationDiverged as err:
        if sm.config["study"]["on_divergence"] == "record" and out.exists():
            log.warning("%s; recorded as %s with status 'diverged' (study.on_divergence)",
                        err, out)
        else:
            if out.exists():
                os.replace(out, out.with_name("run.diverged.h5"))
            raise SimulationDiverged(f"{err} Set study.on_divergence: record to keep going "
                                     "and report it as diverged.") from None
