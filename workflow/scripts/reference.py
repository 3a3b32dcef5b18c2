"""Snakemake script: solve the reference cavity and write results/reference/ (non-dimensional)."""

import logging
from pathlib import Path

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.reference import solve_reference, write_reference

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = logging.getLogger("sphcore.reference.script")
log.setLevel(logging.INFO)
handler = logging.FileHandler(smk.log[0])
handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
log.addHandler(handler)
p = smk.params
re = None if p.re is None else float(p.re)
log.info("solving %s, n_cells=%s, grading=%s", "Stokes" if re is None else f"Re={re}",
         p.n_cells, p.grading)
try:
    ref = solve_reference(n_cells=int(p.n_cells), grading=float(p.grading), re=re)
    log.info("%s: %.2f s, residual %.1e, psi_min %.6f U L at (%.4f, %.4f) L", ref.mesh,
             ref.solve_seconds, ref.residual, ref.psi_min, ref.vortex_x, ref.vortex_y)
    write_reference(ref, Path(smk.output[0]).parent, grid_n=int(p.grid_n), line_n=int(p.line_n),
                    length=float(p.length), speed=float(p.speed), config=dict(p.items()))
except (ValueError, RuntimeError) as err:
    log.error("reference step failed: %s", err)
    raise SystemExit(f"reference step failed: {err}") from None
log.info("wrote %s", ", ".join(smk.output))
