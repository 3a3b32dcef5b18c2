"""Rule tables: every case's metrics (a scheme column), the metrics over time, the seed
summary with intervals, and the paper's claims decided per scheme (results/tables/*.csv;
docs/postprocessing.md defines every column). With several regimes, every table is built per
regime (its own common mask, steadiness and claims) and carries regime and reynolds columns."""

from pathlib import Path

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.post.config import PostConfig
from sphcore.post.study_tables import build_regime_tables, build_tables
from sphcore.post.tables import read_profiles, write_csv
from sphcore.runtime.logs import step_logging
from sphcore.study.regimes import regimes, viscous_ratios

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], "tables") as log:
    config = PostConfig.from_dict(dict(sm.params.post))
    inputs = {name: list(getattr(sm.input, name)) for name in ("metrics", "series", "fields",
                                                              "profiles")}
    resolutions = list(sm.config["study"]["resolutions"])
    # run health: dt / viscous limit of every scheme and n, per regime
    ratios = {r.name: viscous_ratios(sm.config, r, resolutions) for r in regimes(sm.config)}
    if sm.params.regimes is None:
        (only,) = ratios.values()
        tables = build_tables(inputs["metrics"], inputs["series"], inputs["fields"], config,
                              only)
        profiles = read_profiles(inputs["profiles"])
    else:
        regime_of = {case: tuple(v) for case, v in dict(sm.params.regimes).items()}
        tables, profiles = build_regime_tables(
            inputs, lambda path: regime_of[str(Path(path).parent)], config, ratios)
    for name, table in tables.items():
        write_csv(table, sm.output[name] if name != "metrics_summary" else sm.output.summary)
    write_csv(profiles, sm.output.profiles)
    for row in tables["claims"].itertuples():
        log.info("%s%s claim %d: %s -> %s (%s; %s)", row.scheme,
                 f" {row.regime}" if "regime" in tables["claims"] else "", row.claim_id,
                 row.claim, row.verdict, row.holds_at, row.by_measure)
