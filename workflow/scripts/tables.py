"""Rule tables: every case's metrics and profiles in one table each, the per-seed summary and
the check of the paper's conclusions (results/tables/*.csv)."""

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.analysis import (
    PostConfig,
    evaluate_claims,
    metrics_summary,
    read_metrics,
    read_profiles,
    write_csv,
)
from sphcore.logs import step_logging

sm = snakemake  # noqa: F821 (injected by Snakemake)
with step_logging(sm.log[0], "tables") as log:
    config = PostConfig.from_dict(dict(sm.params.post))
    metrics = read_metrics(sm.input.metrics)
    write_csv(metrics, sm.output.metrics)
    write_csv(metrics_summary(metrics), sm.output.summary)
    write_csv(read_profiles(sm.input.profiles), sm.output.profiles)
    claims = evaluate_claims(metrics, config)
    write_csv(claims, sm.output.claims)
    for row in claims.itertuples():
        log.info("claim %d: %s -> %s %s", row.claim_id, row.claim, row.verdict, row.note)
