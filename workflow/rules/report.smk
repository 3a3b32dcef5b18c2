# The summary report: results/report/summary.html (self-contained) and summary.pdf, from the
# tables, figures, animations, reference summary and relaxation files. Uses CASES, ALL_KEYS,
# SCHEMES, RELAXED_KEYS, relax_file(), FIGURES and HEADLINE_FIGURES from common.smk; benchmark
# files under benchmarks/ are read if present (not inputs).

# The per-seed summary table exists (and is shown as mean ± interval) only when several seeds run.
REPORT_SUMMARY = (
    ["results/tables/metrics_summary.csv"] if len(config["study"].get("seeds", [1])) > 1 else []
)
# The HTML shows the three layouts at 60^2 (or the finest n) of each scheme as animations, the
# PDF their frame strips (report_animations, report_strips in common.smk).
# the nearest-neighbour figure of the initial layouts, where the workflow makes it
REPORT_LAYOUT_QUALITY = (
    ["results/figures/fig_layout_quality.png"]
    if any(r.name == "layout_quality" for r in workflow.rules)
    else []
)
# The sensitivity studies are a separate target (`snakemake sensitivity`); once their table
# exists it is an input here, so the next `all` adds the section and keeps it current.
REPORT_SENSITIVITY = [
    p
    for p in ("results/sensitivity/sensitivity.csv", "results/sensitivity/fig_sensitivity.png")
    if Path(p).exists()
]


localrules:
    report,


rule report:
    input:
        metrics="results/tables/metrics.csv",
        claims="results/tables/claims.csv",
        claim_parts="results/tables/claim_parts.csv",
        series="results/tables/metrics_over_time.csv",
        summary=REPORT_SUMMARY,
        figures=lambda w: [
            regime_path(f"results/figures/{RD}{scheme}/{fig}.png", regime_of(w))
            for scheme in SCHEMES
            for fig in FIGURES
        ],
        headline=lambda w: [
            regime_path(f"results/figures/{RD}{fig}.png", regime_of(w)) for fig in HEADLINE_FIGURES
        ],
        strips=report_strips,
        animations=report_animations,
        layout_quality=REPORT_LAYOUT_QUALITY,
        sensitivity=REPORT_SENSITIVITY,
        reference=lambda w: f"{reference_dir(regime_of(w))}/summary.json",
        relax=lambda w: [
            relax_file(k) for k in RELAXED_KEYS if CASES.loc[k, "regime"] == regime_of(w)
        ],
    output:
        **{ext: f"results/report/{RD}summary.{ext}" for ext in REPORT_FORMATS},
    params:
        # the report block only shapes the report; listed so that changing it reruns this rule
        options=canonical(config.get("report", {})),
        # several regimes: this report's (its tables are read for it alone)
        regime=lambda w: (
            {
                "name": regime_of(w),
                "reynolds": REGIMES[regime_of(w)].reynolds,
                "t_end": REGIMES[regime_of(w)].t_end,
            }
            if SEVERAL_REGIMES
            else None
        ),
        code=source_hash(("present",)),
        assets=REPORT_ASSETS_HASH,
    priority: PRIORITY_CLOSING
    log:
        f"logs/report/{RD}report.log" if SEVERAL_REGIMES else "logs/report.log",
    # the figures are re-encoded on two threads; the report is the study's last job
    threads: 2
    conda:
        ENV
    script:
        "../scripts/report.py"


if SEVERAL_REGIMES:

    localrules:
        regimes,

    rule regimes:
        input:
            claims="results/tables/claims.csv",
            metrics="results/tables/metrics.csv",
            series="results/tables/metrics_over_time.csv",
            reports=[f"results/report/{r}/summary.html" for r in REGIME_NAMES],
        output:
            **({} if NO_PDF else {"report_pdf": "results/report/summary.pdf"}),
            table="results/tables/regimes.csv",
            png="results/figures/fig_regimes.png",
            pdf="results/figures/fig_regimes.pdf",
            html="results/report/summary.html",
        params:
            title=config.get("report", {}).get("title", ""),
            length=config["physics"]["length"],
            lid_speed=config["physics"]["lid_speed"],
            dpi=config["postprocessing"]["dpi"],
            average_last=config["postprocessing"]["claim_average_last"],
            code=source_hash(("post/regimes", "present")),
            assets=REPORT_ASSETS_HASH,
        priority: PRIORITY_CLOSING
        log:
            "logs/report/regimes.log",
        conda:
            ENV
        script:
            "../scripts/regimes.py"
