# Sensitivity studies, a separate target (`snakemake -j2 sensitivity`, not part of `all`):
# does "80^2 is worse than 60^2" survive a smaller dt (paper), does the tvf answer depend on c0?
# Runs start from the main study's initial layouts and write below results/sensitivity/.

SENS = config["sensitivity"]
# the variants change the configured study's numerics: a study of several regimes has none
SENS_KEYS = [
    f"{v}/{scheme}/{d}_{n}"
    for v, by_scheme in SENSITIVITY_VARIANTS.items()
    if v in SENS["variants"]
    for scheme in by_scheme
    if scheme in SCHEMES
    for d in SENS["distributions"]
    for n in SENS["resolutions"]
    if not SEVERAL_REGIMES
]


wildcard_constraints:
    variant="|".join(SENSITIVITY_VARIANTS),


rule simulate_variant:
    input:
        "results/runs/{scheme}/{case}/initial.h5",
    output:
        run="results/sensitivity/{variant}/{scheme}/{case}/run.h5",
    params:
        case=get_case_params,
        scheme=get_variant_json,
        snapshots=config["numerics"]["snapshots"],
        history_every=config["numerics"]["history_every"],
        solver=SOLVER_HASH,
    log:
        "logs/sensitivity/{variant}/{scheme}/{case}.log",
    threads: config["resources"]["threads_per_run"]
    resources:
        mem_mb=config["resources"]["mem_mb_per_run"],
        runtime=sph_runtime,
    conda:
        ENV
    script:
        "../scripts/simulate.py"


rule fields_variant:
    input:
        run="results/sensitivity/{variant}/{scheme}/{case}/run.h5",
        reference="results/reference/stokes.h5",
    output:
        fields="results/sensitivity/{variant}/{scheme}/{case}/fields.h5",
        profiles="results/sensitivity/{variant}/{scheme}/{case}/profiles.csv",
        metrics="results/sensitivity/{variant}/{scheme}/{case}/metrics.json",
        series="results/sensitivity/{variant}/{scheme}/{case}/metrics_over_time.csv",
    params:
        post=canonical(config_subset(POST, FIELDS_KEYS)),
        code=ANALYSIS_HASH,
    log:
        "logs/sensitivity/fields/{variant}/{scheme}/{case}.log",
    conda:
        ENV
    script:
        "../scripts/fields.py"


rule sensitivity_table:
    input:
        variants=[f"results/sensitivity/{k}/metrics.json" for k in SENS_KEYS],
        main=[
            f"{case_dir(k)}/metrics.json"
            for k in ALL_KEYS
            if CASES.loc[k, "n"] in SENS["resolutions"]
            and CASES.loc[k, "start"] == "layout"
            and CASES.loc[k, "distribution"] in SENS["distributions"]
        ],
    output:
        table="results/sensitivity/sensitivity.csv",
        png="results/sensitivity/fig_sensitivity.png",
        pdf="results/sensitivity/fig_sensitivity.pdf",
    params:
        post=canonical(config_subset(POST, FIGURE_KEYS)),
        code=source_hash(("study/sensitivity", "present/figures")),
    log:
        "logs/sensitivity/table.log",
    conda:
        ENV
    script:
        "../scripts/sensitivity.py"


rule sensitivity:
    input:
        "results/sensitivity/sensitivity.csv",
        "results/sensitivity/fig_sensitivity.png",
