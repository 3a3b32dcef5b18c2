# SPH stages: initial layout -> [pre-relaxation] -> sheared run.


rule initial:
    output:
        initial_file("{base}"),
    params:
        case=lambda w: get_case_params(w.base),
        layout=get_layout_json(),
        solver=SOLVER_HASH,
    log:
        "logs/initial/{base}.log",
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    conda:
        ENV
    script:
        "../scripts/initial.py"


rule relax:
    input:
        lambda w: initial_file(CASES.loc[w.relaxed_case, "parent"]),
    output:
        relax_file("{relaxed_case}"),
    params:
        case=lambda w: get_case_params(w.relaxed_case),
        scheme=get_scheme_json(),
        relaxation=config["relaxation"],
        solver=SOLVER_HASH,
    log:
        "logs/relax/{relaxed_case}.log",
    benchmark:
        "benchmarks/relax/{relaxed_case}.tsv"
    threads: config["resources"]["threads_per_run"]
    resources:
        mem_mb=config["resources"]["mem_mb_per_run"],
        runtime=config["resources"]["runtime_min_per_run"],
    conda:
        ENV
    script:
        "../scripts/relax.py"


rule simulate:
    input:
        get_start_file,
    output:
        run_file("{case}"),
    params:
        case=lambda w: get_case_params(w.case),
        scheme=get_scheme_json(),
        snapshot_every=config["numerics"]["snapshot_every"],
        history_every=config["numerics"]["history_every"],
        solver=SOLVER_HASH,
    log:
        "logs/simulate/{case}.log",
    benchmark:
        "benchmarks/simulate/{case}.tsv"
    threads: config["resources"]["threads_per_run"]
    resources:
        mem_mb=config["resources"]["mem_mb_per_run"],
        runtime=config["resources"]["runtime_min_per_run"],
    conda:
        ENV
    script:
        "../scripts/simulate.py"
