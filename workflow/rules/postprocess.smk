# Postprocessing: per-case fields/profiles/metrics, then the aggregate tables and figures.
# Uses CASES, ALL_CASES, RELAXED_CASES, run_file() and relax_file() from common.smk.

from sphcore.analysis import CLAIM_KEYS, FIELDS_KEYS, FIGURE_KEYS, config_subset
# Code versions as params: editing the analysis (or figure) code reruns what it made.
ANALYSIS_HASH = source_hash(("analysis",))
FIGURES_HASH = source_hash(("analysis", "figures"))
POST = config.get("postprocessing", {})


localrules:
    tables,
    figures,


rule fields:
    input:
        run=run_file("{case}"),
        reference="results/reference/stokes.h5",
    output:
        fields="results/runs/{case}/fields.h5",
        profiles="results/runs/{case}/profiles.csv",
        metrics="results/runs/{case}/metrics.json",
    params:
        post=config_subset(POST, FIELDS_KEYS),
        code=ANALYSIS_HASH,
    log:
        "logs/fields/{case}.log",
    benchmark:
        "benchmarks/fields/{case}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        ENV
    script:
        "../scripts/fields.py"


rule tables:
    input:
        metrics=expand("results/runs/{case}/metrics.json", case=ALL_CASES),
        profiles=expand("results/runs/{case}/profiles.csv", case=ALL_CASES),
    output:
        metrics=report("results/tables/metrics.csv", caption="../report/table_metrics.rst",
                       category="Tables"),
        summary=report("results/tables/metrics_summary.csv",
                       caption="../report/table_metrics_summary.rst", category="Tables"),
        profiles=report("results/tables/profiles.csv", caption="../report/table_profiles.rst",
                        category="Tables"),
        claims=report("results/tables/claims.csv", caption="../report/table_claims.rst",
                      category="Tables"),
    params:
        post=config_subset(POST, CLAIM_KEYS),
        code=ANALYSIS_HASH,
    log:
        "logs/tables.log",
    conda:
        ENV
    script:
        "../scripts/tables.py"


rule figures:
    input:
        fields=expand("results/runs/{case}/fields.h5", case=ALL_CASES),
        metrics="results/tables/metrics.csv",
        profiles="results/tables/profiles.csv",
        reference="results/reference/stokes.h5",
        relax=[relax_file(case) for case in RELAXED_CASES],
    output:
        **{f"{fig}_png": report(f"results/figures/{fig}.png", caption=f"../report/{fig}.rst",
                                category="Figures") for fig in FIGURES},
        **{f"{fig}_pdf": f"results/figures/{fig}.pdf" for fig in FIGURES},
    params:
        post=config_subset(POST, FIGURE_KEYS),
        distributions=config["study"]["distributions"],
        resolutions=config["study"]["resolutions"],
        code=FIGURES_HASH,
    log:
        "logs/figures.log",
    conda:
        ENV
    script:
        "../scripts/figures.py"
