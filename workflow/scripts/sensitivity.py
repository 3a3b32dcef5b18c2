"""Rule sensitivity_table: the sensitivity runs against the main study's (error and noise at
60^2 and 80^2, their ratio) as a table and a figure (sphcore.study.sensitivity)."""

from pathlib import Path

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)
import matplotlib

matplotlib.use("Agg")

import pandas as pd  # noqa: E402

from sphcore.post.metrics import read_metrics  # noqa: E402
from sphcore.post.tables import write_csv  # noqa: E402
from sphcore.present.figures.assemble import save_figure  # noqa: E402
from sphcore.present.figures.extra import fig_sensitivity  # noqa: E402
from sphcore.runtime.logs import step_logging  # noqa: E402
from sphcore.study.sensitivity import sensitivity_table  # noqa: E402

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], "sensitivity table"):
    # results/sensitivity/{variant}/{scheme}/{case}/metrics.json
    variants = pd.concat([read_metrics([p]).assign(variant=Path(p).parts[-4])
                          for p in sm.input.variants], ignore_index=True)
    table = sensitivity_table(read_metrics(sm.input.main), variants)
    write_csv(table, sm.output.table)
    save_figure(fig_sensitivity(table), [sm.output.png, sm.output.pdf],
                dpi=sm.params.post.get("dpi", 200))
