"""Rule headline_figure: the figures that show both schemes side by side: error and noise
against n (fig_schemes) and over time (fig_over_time), PNG and PDF
(sphcore.present.figures.headline)."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)
import matplotlib

matplotlib.use("Agg")

import pandas as pd  # noqa: E402

from sphcore.post.config import PostConfig, config_subset  # noqa: E402
from sphcore.post.study_tables import quoted_metrics  # noqa: E402
from sphcore.post.tables import one_regime  # noqa: E402
from sphcore.present.figures.assemble import save_figure  # noqa: E402
from sphcore.present.figures.headline import fig_over_time, fig_schemes  # noqa: E402
from sphcore.runtime.logs import step_logging  # noqa: E402

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], "headline figures"):
    post = dict(sm.params.post)
    dpi = post.get("dpi", 200)
    regime = getattr(sm.wildcards, "regime", None)  # a study of several regimes: this one's
    series = one_regime(pd.read_csv(sm.input.series), regime)
    # one value per quantity: the claims' mean over the last stored instants
    metrics = quoted_metrics(one_regime(pd.read_csv(sm.input.metrics), regime), series,
                             PostConfig.from_dict(config_subset(post, ("claim_average_last",))))
    figures = {"fig_schemes": fig_schemes(metrics),
               "fig_over_time": fig_over_time(series, spin_up_s=post.get("spin_up_s", 0.05))}
    for name, fig in figures.items():
        save_figure(fig, [sm.output[f"{name}_png"], sm.output[f"{name}_pdf"]], dpi=dpi)
