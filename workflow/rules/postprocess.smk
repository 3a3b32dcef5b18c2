# Postprocessing: per-case fields/profiles/metrics, then the aggregate tables and figures.
# Uses CASES, ALL_KEYS, RELAXED_KEYS, case_dir(), keys_of() and relax_file() from common.smk.

from sphcore.post.config import CLAIM_KEYS, FIELDS_KEYS, FIGURE_KEYS, config_subset

# Code versions as params: editing the analysis (or figure) code reruns what it made.
ANALYSIS_HASH = source_hash(("post", "solver/kernel_arrays"))
FIGURES_HASH = source_hash(("post", "solver/kernel_arrays", "present/figures", "present/names"))
POST = config.get("postprocessing", {})


localrules:
    tables,
    figures,
    headline_figure,


rule fields:
    input:
        run="results/runs/{scheme}/{case}/run.h5",
        reference=get_case_reference,
    output:
        fields="results/runs/{scheme}/{case}/fields.h5",
        profiles="results/runs/{scheme}/{case}/profiles.csv",
        metrics="results/runs/{scheme}/{case}/metrics.json",
        series="results/runs/{scheme}/{case}/metrics_over_time.csv",
    params:
        post=canonical(config_subset(POST, FIELDS_KEYS)),
        code=ANALYSIS_HASH,
    priority: PRIORITY_FIELDS
    log:
        "logs/fields/{scheme}/{case}.log",
    benchmark:
        "benchmarks/fields/{scheme}/{case}.tsv"
    conda:
        ENV
    script:
        "../scripts/fields.py"


rule tables:
    input:
        metrics=[f"{case_dir(k)}/metrics.json" for k in ALL_KEYS],
        profiles=[f"{case_dir(k)}/profiles.csv" for k in ALL_KEYS],
        series=[f"{case_dir(k)}/metrics_over_time.csv" for k in ALL_KEYS],
        fields=[f"{case_dir(k)}/fields.h5" for k in ALL_KEYS],
    output:
        metrics=report(
            "results/tables/metrics.csv", caption="../report/table_metrics.rst", category="Tables"
        ),
        summary=report(
            "results/tables/metrics_summary.csv",
            caption="../report/table_metrics_summary.rst",
            category="Tables",
        ),
        profiles=report(
            "results/tables/profiles.csv",
            caption="../report/table_profiles.rst",
            category="Tables",
        ),
        claims=report(
            "results/tables/claims.csv", caption="../report/table_claims.rst", category="Tables"
        ),
        claim_parts="results/tables/claim_parts.csv",
        claims_over_time="results/tables/claims_over_time.csv",
        metrics_over_time="results/tables/metrics_over_time.csv",
    params:
        post=canonical(config_subset(POST, CLAIM_KEYS)),
        # several regimes: each case's regime and Re (tables and claims per regime)
        regimes=(
            {
                case_dir(k): [CASES.loc[k, "regime"], float(CASES.loc[k, "reynolds"])]
                for k in ALL_KEYS
            }
            if SEVERAL_REGIMES
            else None
        ),
        code=ANALYSIS_HASH,
    priority: PRIORITY_CLOSING
    log:
        "logs/tables.log",
    conda:
        ENV
    script:
        "../scripts/tables.py"


rule figures:
    input:
        fields=lambda w: [f"{case_dir(k)}/fields.h5" for k in keys_of(w.scheme, regime_of(w))],
        metrics="results/tables/metrics.csv",
        series="results/tables/metrics_over_time.csv",
        profiles="results/tables/profiles.csv",
        reference=lambda w: f"{reference_dir(regime_of(w))}/stokes.h5",
        relax=lambda w: [
            relax_file(k) for k in RELAXED_KEYS if k in keys_of(w.scheme, regime_of(w))
        ],
    output:
        **{
            f"{fig}_png": report(
                f"results/figures/{RD}{{scheme}}/{fig}.png",
                caption=f"{CAPTIONS_DIR}/{fig}.rst",
                category="Figures",
                subcategory="{scheme}",
            )
            for fig in FIGURES
        },
        **{f"{fig}_pdf": f"results/figures/{RD}{{scheme}}/{fig}.pdf" for fig in FIGURES},
    params:
        post=canonical(config_subset(POST, FIGURE_KEYS)),
        distributions=config["study"]["distributions"],
        resolutions=config["study"]["resolutions"],
        code=FIGURES_HASH,
    priority: PRIORITY_CLOSING
    log:
        f"logs/figures/{RD}{{scheme}}.log",
    conda:
        ENV
    script:
        "../scripts/figures.py"


rule headline_figure:
    input:
        metrics="results/tables/metrics.csv",
        series="results/tables/metrics_over_time.csv",
    output:
        **{
            f"{fig}_png": report(
                f"results/figures/{RD}{fig}.png",
                caption=f"{CAPTIONS_DIR}/{fig}.rst",
                category="Figures",
            )
            for fig in HEADLINE_FIGURES
        },
        **{f"{fig}_pdf": f"results/figures/{RD}{fig}.pdf" for fig in HEADLINE_FIGURES},
    params:
        post=canonical(config_subset(POST, FIGURE_KEYS + ("spin_up_s",))),
        code=FIGURES_HASH,
    priority: PRIORITY_HEADLINE
    log:
        f"logs/figures/{RD}headline.log",
    conda:
        ENV
    script:
        "../scripts/headline_figure.py"


rule layout_quality:
    input:
        layouts=layout_files(),
    output:
        table=report(
            "results/tables/layout_quality.csv",
            caption="../report/table_layout_quality.rst",
            category="Tables",
        ),
        png=report(
            "results/figures/fig_layout_quality.png",
            caption=f"{CAPTIONS_DIR}/fig_layout_quality.rst",
            category="Figures",
        ),
        pdf="results/figures/fig_layout_quality.pdf",
    params:
        post=canonical(config_subset(POST, FIGURE_KEYS)),
        code=source_hash(("cavity/packing", "solver", "present/figures")),
    log:
        "logs/layout_quality.log",
    conda:
        ENV
    script:
        "../scripts/layout_quality.py"
