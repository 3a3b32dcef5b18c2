"""Rule tables: every case's metrics (a scheme column), the metrics over time, the seed
summary with intervals, and the paper's claims decided per scheme (results/tables/*.csv;
docs/postprocessing.md defines every column)."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.post.config import PostConfig
from sphcore.post.study_tables import build_tables
from sphcore.post.tables import read_profiles, write_csv
from sphcore.runtime.logs import step_logging

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], "tables") as log:
    config = PostConfig.from_dict(dict(sm.params.post))
    tables = build_tables(sm.input.metrics, sm.input.series, sm.input.fields, config)
    for name, table in tables.items():
        write_csv(table, sm.output[name] if name != "metrics_summary" else sm.output.summary)
    write_csv(read_profiles(sm.input.profiles), sm.output.profiles)
    for row in tables["claims"].itertuples():
        log.info("%s claim %d: %s -> %s (%s; %s)", row.scheme, row.claim_id, row.claim,
                 row.verdict, row.holds_at, row.by_measure)
