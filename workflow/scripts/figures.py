"""Rule figures: the paper's Figures 1-5 and the extra figures, PNG and PDF
(results/figures/*; see sphcore.present.figures.assemble)."""

from pathlib import Path

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)
import matplotlib

matplotlib.use("Agg")

import pandas as pd  # noqa: E402

from sphcore.files.runs import read_run  # noqa: E402
from sphcore.post.config import PostConfig  # noqa: E402
from sphcore.post.fields import read_fields  # noqa: E402
from sphcore.post.interpolation import reference_grid  # noqa: E402
from sphcore.post.metrics import history_curve  # noqa: E402
from sphcore.post.study_tables import quoted_metrics  # noqa: E402
from sphcore.post.tables import one_regime  # noqa: E402
from sphcore.present.figures.assemble import save_figure, study_figures  # noqa: E402
from sphcore.reference import load_reference  # noqa: E402
from sphcore.runtime.logs import step_logging  # noqa: E402

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], f"figures {sm.wildcards.scheme}") as log:
    config = PostConfig.from_dict(dict(sm.params.post))
    # a diverged run (study.on_divergence: record) shows its last state, not a flow: leave it out
    cases = [c for c in (read_fields(p) for p in sm.input.fields)
             if c.meta.get("status") == "complete" and c.meta.get("start") != "packed"]
    regime = getattr(sm.wildcards, "regime", None)  # a study of several regimes: this one's
    # one value per quantity: the claims' mean over the last stored instants
    metrics = quoted_metrics(one_regime(pd.read_csv(sm.input.metrics), regime),
                             one_regime(pd.read_csv(sm.input.series), regime), config)
    # the paper's figures show its cases and the relaxed twin; packed starts have their own
    metrics = metrics[(metrics["scheme"] == sm.wildcards.scheme)
                      & (metrics.get("start", "layout") != "packed")]
    done = set(metrics.loc[metrics["status"] == "complete", "case_id"])
    for case in sorted(set(metrics["case_id"]) - done):
        log.warning("%s did not complete: left out of the figures", case)
    metrics = metrics[metrics["case_id"].isin(done)]
    profiles = one_regime(pd.read_csv(sm.input.profiles), regime)
    profiles = profiles[(profiles["scheme"] == sm.wildcards.scheme)
                        & profiles["case_id"].isin(done)]
    ref = load_reference(sm.input.reference)
    reference = (*reference_grid(ref.velocity, 100), (ref.vortex_x, ref.vortex_y))
    relax_curves = {}
    for path in sm.input.relax:
        relax = read_run(path, snapshots=False)
        p = relax.params
        # relax files live at results/runs/{scheme}/{case}/relax.h5
        relax_curves[Path(path).parent.name] = history_curve(relax.history, p["length"],
                                                             p["lid_speed"], p["rho0"])
    figs = study_figures(cases, metrics, profiles, sm.params.distributions,
                         sm.params.resolutions, reference, relax_curves)
    outputs = dict(sm.output.items())
    for name, fig in figs.items():
        if f"{name}_png" not in outputs:
            log.info("skipped %s (not an output of this rule)", name)
            continue
        save_figure(fig, [outputs[f"{name}_png"], outputs[f"{name}_pdf"]], dpi=config.dpi)
        log.info("wrote %s (png, pdf)", name)
