"""Rule regimes (a study of several regimes): the regime table (results/tables/regimes.csv),
the layout effect over time (fig_regimes) and the opening report that links each regime's."""

from pathlib import Path

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)
import matplotlib

matplotlib.use("Agg")

import pandas as pd  # noqa: E402

from sphcore.post.regimes import layout_effect_over_time, regime_table  # noqa: E402
from sphcore.post.tables import write_csv  # noqa: E402
from sphcore.present.figures.assemble import save_figure  # noqa: E402
from sphcore.present.figures.regimes import fig_regimes  # noqa: E402
from sphcore.present.report.pdf_support import pdf_unavailable  # noqa: E402
from sphcore.present.report.regimes import render_regimes_report  # noqa: E402
from sphcore.runtime.logs import step_logging  # noqa: E402

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], "regimes") as log:
    series = pd.read_csv(sm.input.series)
    effect = layout_effect_over_time(series, float(sm.params.length), float(sm.params.lid_speed))
    table = regime_table(pd.read_csv(sm.input.claims), pd.read_csv(sm.input.metrics), series,
                         int(sm.params.average_last))
    write_csv(table, sm.output.table)
    save_figure(fig_regimes(effect), [sm.output.png, sm.output.pdf], dpi=sm.params.dpi)
    out = Path(sm.output.html)
    links = {Path(p).parent.name: str(Path(p).relative_to(out.parent)) for p in sm.input.reports}
    pdf = getattr(sm.output, "report_pdf", None)
    if pdf is None:
        log.warning("no PDF of the opening report: %s", pdf_unavailable())
    render_regimes_report(table, sm.output.png, sm.params.title, links, out, pdf,
                          int(sm.params.average_last))
    for row in table.itertuples():
        log.info("%s %s: %d of %d claims reproduced", row.regime, row.scheme,
                 row.claims_reproduced, row.claims)
