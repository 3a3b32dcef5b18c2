"""Rule animate: one case's particles over its snapshots as a GIF (output gif), or a static PNG
strip of a few cases (output strip), coloured by initial row or speed; sphcore.present.animate."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)
import matplotlib

matplotlib.use("Agg")

from sphcore.files.runs import read_run_or_quarantine  # noqa: E402
from sphcore.present.animate import animate_run, frame_strip  # noqa: E402
from sphcore.runtime.logs import step_logging  # noqa: E402

sm = snakemake  # noqa: F821 (injected by Snakemake)
wildcards = dict(sm.wildcards.items())
outputs = dict(sm.output.items())
step = f"animate {wildcards.get('scheme', '')}/{wildcards.get('case', 'strip')}"
with step_logging(sm.log[0], step) as log:
    params = dict(sm.params.items())
    colour_by = params.get("colour_by", "row")
    if "gif" in outputs:
        read_run_or_quarantine(sm.input.run, snapshots=False)  # a damaged run: rerun it
        animate_run(sm.input.run, outputs["gif"], colour_by=colour_by,
                    fps=params.get("fps", 4), dpi=params.get("dpi", 80))
        log.info("wrote %s (colour by %s)", outputs["gif"], colour_by)
    if "strip" in outputs:
        frame_strip(list(sm.input.runs), outputs["strip"], colour_by=colour_by,
                    instants=params.get("instants", 4), dpi=params.get("strip_dpi", 150))
        log.info("wrote %s (%d runs, colour by %s)", outputs["strip"], len(sm.input.runs),
                 colour_by)
