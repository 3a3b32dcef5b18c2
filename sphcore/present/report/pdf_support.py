"""Whether this machine can write the PDF report: WeasyPrint lays out text with the Pango
library of the system (not a Python package). Read when the workflow is built, so it imports
nothing heavy."""

from __future__ import annotations

import ctypes.util
import os
from collections.abc import Mapping

PANGO_LIBRARIES = ("pango-1.0", "pangoft2-1.0")


def pdf_unavailable(environ: Mapping[str, str] | None = None) -> str | None:
    """Why no PDF report can be written here, in one sentence, or None when it can.
    ``SPHCORE_PDF=0`` asks for the HTML report alone."""
    environ = os.environ if environ is None else environ
    if environ.get("SPHCORE_PDF", "1") == "0":
        return "SPHCORE_PDF=0 asks for the HTML report alone"
    missing = [f"lib{name}" for name in PANGO_LIBRARIES if ctypes.util.find_library(name) is None]
    if missing:
        return (f"WeasyPrint needs the Pango library, and {', '.join(missing)} is not installed "
                "(Debian/Ubuntu: apt-get install libpango-1.0-0 libpangoft2-1.0-0; or run with "
                "--sdm conda)")
    return None
