"""Makes ``import sphcore`` find this checkout in a job whose environment does not have the
package installed (a --use-conda environment): Snakemake puts this directory on sys.path, and
this module appends the repository root after it. An installed sphcore still wins.

Every job script imports this module first, so it also applies the job process's run-time
settings (sphcore.runtime.configure: Numba's keyed cache, the exit without final collections,
Numba's registries without SciPy's BLAS probe)."""

import sys
from pathlib import Path

_ROOT = str(Path(__file__).resolve().parents[2])
if _ROOT not in sys.path:
    sys.path.append(_ROOT)

from sphcore.runtime import configure  # noqa: E402 (needs the path above)

configure()
