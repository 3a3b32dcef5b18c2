"""Rule paraview: the ParaView view of one run file (sphcore.files.xdmf): run.xdmf and its
companion run.xdmf.h5 beside run.h5."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.files.xdmf import write_xdmf
from sphcore.runtime.logs import step_logging

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"paraview view of {sm.input[0]}"):
    write_xdmf(sm.input[0], sm.output.xdmf)
