"""Logging for workflow steps: everything to the step's log file, an expected failure as one
sentence naming the step and the log, and a warning when the step's parallel loops ran on
Numba's slow threading layer."""

from __future__ import annotations

import contextlib
import logging
import sys
from collections.abc import Iterator
from pathlib import Path

from sphcore.records import SimulationDiverged
from sphcore.runtime.threading_layer import slow_layer_warning


@contextlib.contextmanager
def step_logging(log_path: str | Path, step: str) -> Iterator[logging.Logger]:
    """Log INFO and above to ``log_path``; turn an expected failure into one line on stderr
    (naming the step and pointing at the log) and exit status 1 instead of a deep traceback."""
    path = Path(log_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handler = logging.FileHandler(path, mode="w")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    root = logging.getLogger()
    root.addHandler(handler)
    root.setLevel(logging.INFO)
    log = logging.getLogger("sphcore")
    try:
        yield log
    except (SimulationDiverged, ValueError, FileNotFoundError, KeyError) as err:
        log.error("%s failed: %s", step, err)
        print(f"{step} failed: {err} (log: {path})", file=sys.stderr)
        sys.exit(1)
    finally:
        if (slow := slow_layer_warning()) is not None:
            log.warning("%s: %s", step, slow)
        root.removeHandler(handler)
        handler.close()
