# The summary report: results/report/summary.html (self-contained) and summary.pdf, from the
# tables, figures, animations, reference summary and relaxation files. Uses CASES, ALL_KEYS,
# SCHEMES, RELAXED_KEYS, relax_file(), FIGURES and HEADLINE_FIGURES from common.smk; benchmark
# files under benchmarks/ are read if present (not inputs).

# The per-seed summary table exists (and is shown as mean ± interval) only when several seeds run.
REPORT_SUMMARY = (
    ["results/tables/metrics_summary.csv"] if len(config["study"].get("seeds", [1])) > 1 else []
)
# The HTML shows the three layouts at 60^2 (or the finest n when 60 is not studied) of each
# scheme as animations (first seed), the PDF the frame strip of the same runs.
REPORT_STRIP_N = 60 if 60 in config["study"]["resolutions"] else max(config["study"]["resolutions"])
REPORT_ANIMATIONS = (
    [f"results/animations/{k}.gif" for k in ALL_KEYS
     if CASES.loc[k, "n"] == REPORT_STRIP_N and CASES.loc[k, "start"] == "layout"
     and CASES.loc[k, "seed"] == config["study"]["seeds"][0]]
    if config["postprocessing"]["animations"] else []
)
# the nearest-neighbour figure of the initial layouts, where the workflow makes it
REPORT_LAYOUT_QUALITY = (
    ["results/figures/fig_layout_quality.png"]
    if any(r.name == "layout_quality" for r in workflow.rules) else []
)
# The sensitivity studies are a separate target (`snakemake sensitivity`); once their table
# exists it is an input here, so the next `all` adds the section and keeps it current.
REPORT_SENSITIVITY = [p for p in ("results/sensitivity/sensitivity.csv",
                                  "results/sensitivity/fig_sensitivity.png")
                      if Path(p).exists()]
REPORT_STRIPS = (
    [f"results/figures/{scheme}/particles_strip.png" for scheme in SCHEMES]
    if config["postprocessing"]["animations"] else []
)


localrules:
    report,


rule report:
    input:
        metrics="results/tables/metrics.csv",
        claims="results/tables/claims.csv",
        claim_parts="results/tables/claim_parts.csv",
        series="results/tables/metrics_over_time.csv",
        summary=REPORT_SUMMARY,
        figures=expand("results/figures/{scheme}/{fig}.png", scheme=SCHEMES, fig=FIGURES),
        headline=expand("results/figures/{fig}.png", fig=HEADLINE_FIGURES),
        strips=REPORT_STRIPS,
        animations=REPORT_ANIMATIONS,
        layout_quality=REPORT_LAYOUT_QUALITY,
        sensitivity=REPORT_SENSITIVITY,
        reference="results/reference/summary.json",
        relax=[relax_file(key) for key in RELAXED_KEYS],
    output:
        html="results/report/summary.html",
        pdf="results/report/summary.pdf",
    params:
        # the report block only shapes the report; listed so that changing it reruns this rule
        options=canonical(config.get("report", {})),
        code=source_hash(("present",)),
    priority: PRIORITY_CLOSING
    log:
        "logs/report.log",
    # the figures are re-encoded on two threads; the report is the study's last job
    threads: 2
    conda:
        ENV
    script:
        "../scripts/report.py"
