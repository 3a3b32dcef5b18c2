"""Makes ``import sphcore`` find this checkout in a job whose environment does not have the
package installed (a --use-conda environment): Snakemake puts this directory on sys.path, and
this module appends the repository root after it. An installed sphcore still wins.

Every job script imports this module first, so it also lets the job's process end without
the interpreter's last garbage collections (sphcore.process_exit: 0.25-0.35 s per job that
has loaded Numba) and load Numba's type registries without SciPy's BLAS probe
(sphcore.blas_probe: 0.23 s per job that loads Numba)."""

import sys
from pathlib import Path

_ROOT = str(Path(__file__).resolve().parents[2])
if _ROOT not in sys.path:
    sys.path.append(_ROOT)

from sphcore.blas_probe import skip_numba_blas_probe  # noqa: E402 (needs the path above)
from sphcore.process_exit import skip_final_collections  # noqa: E402

skip_final_collections()
skip_numba_blas_probe()
