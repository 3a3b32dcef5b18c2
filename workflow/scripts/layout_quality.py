"""Rule layout_quality: the quality of every initial layout of the study (regular,
pseudo-random, random, relaxed and packed starts; each scheme's kernel and walls) as a table
and the figure of nearest-neighbour distances (sphcore.cavity.packing.layout_quality)."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)
import matplotlib

matplotlib.use("Agg")

import pandas as pd  # noqa: E402

from sphcore.cavity.packing import quality_row  # noqa: E402
from sphcore.post.tables import write_csv  # noqa: E402
from sphcore.present.figures.assemble import save_figure  # noqa: E402
from sphcore.present.figures.extra import fig_layout_quality  # noqa: E402
from sphcore.runtime.logs import step_logging  # noqa: E402

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], "layout quality"):
    rows, nearest = [], {}
    for path in sm.input.layouts:
        row, nn = quality_row(path)
        rows.append(row)
        nearest[(row["scheme"], row["case_id"])] = nn
    table = pd.DataFrame(rows)
    write_csv(table, sm.output.table)
    save_figure(fig_layout_quality(table, nearest), [sm.output.png, sm.output.pdf],
                dpi=sm.params.post.get("dpi", 200))
