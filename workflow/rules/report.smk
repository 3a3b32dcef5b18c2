# The summary report: results/report/summary.html (self-contained) and summary.pdf, from the
# tables, figures, reference summary and relaxation files. Uses RELAXED_KEYS, relax_file()
# and FIGURES from common.smk; benchmark files under benchmarks/ are read if present (not inputs).

# The per-seed summary table exists (and is shown as mean ± std) only when several seeds run.
REPORT_SUMMARY = (
    ["results/tables/metrics_summary.csv"] if len(config["study"].get("seeds", [1])) > 1 else []
)


localrules:
    report,


rule report:
    input:
        metrics="results/tables/metrics.csv",
        claims="results/tables/claims.csv",
        summary=REPORT_SUMMARY,
        figures=expand("results/figures/{scheme}/{fig}.png", scheme=SCHEMES, fig=FIGURES),
        headline=expand("results/figures/{fig}.png", fig=HEADLINE_FIGURES),
        reference="results/reference/summary.json",
        relax=[relax_file(key) for key in RELAXED_KEYS],
    output:
        html="results/report/summary.html",
        pdf="results/report/summary.pdf",
    params:
        # the report block only shapes the report; listed so that changing it reruns this rule
        options=canonical(config.get("report", {})),
        code=source_hash(("present",)),
    log:
        "logs/report.log",
    conda:
        ENV
    script:
        "../scripts/report.py"
