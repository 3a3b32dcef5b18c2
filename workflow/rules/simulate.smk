# SPH stages per scheme: initial layout -> [pre-relaxation] -> sheared run.
# Threads, memory and wall time default in the profile; a rule states only what differs.


rule initial:
    output:
        "results/runs/{scheme}/{base}/initial.h5",
    priority: size_first("base", chain=0.5)
    params:
        case=lambda w: get_case_params(w, "base"),
        layout=get_layout_json,
        solver=SOLVER_HASH,
    log:
        "logs/initial/{scheme}/{base}.log",
    conda:
        ENV
    script:
        "../scripts/initial.py"


rule relax:
    input:
        get_parent_initial,
    output:
        "results/runs/{scheme}/{relaxed_case}/relax.h5",
    priority: size_first("relaxed_case", chain=0.5)
    params:
        case=lambda w: get_case_params(w, "relaxed_case"),
        scheme=get_scheme_json,
        relaxation=canonical(config["relaxation"]),
        solver=SOLVER_HASH,
    log:
        "logs/relax/{scheme}/{relaxed_case}.log",
    benchmark:
        "benchmarks/relax/{scheme}/{relaxed_case}.tsv"
    threads: config["resources"]["threads_per_run"]
    resources:
        mem_mb=config["resources"]["mem_mb_per_run"],
        runtime=sph_runtime,
    conda:
        ENV
    script:
        "../scripts/relax.py"


rule pack:
    input:
        get_parent_initial,
    output:
        "results/runs/{scheme}/{packed_case}/packed.h5",
    priority: size_first("packed_case", chain=0.5)
    params:
        case=lambda w: get_case_params(w, "packed_case"),
        scheme=get_scheme_json,
        packing=canonical({k: v for k, v in config["packing"].items() if k != "cases"}),
        solver=SOLVER_HASH,
    log:
        "logs/pack/{scheme}/{packed_case}.log",
    benchmark:
        "benchmarks/pack/{scheme}/{packed_case}.tsv"
    threads: config["resources"]["threads_per_run"]
    resources:
        runtime=sph_runtime,
    conda:
        ENV
    script:
        "../scripts/pack.py"


rule simulate:
    input:
        get_start_file,
    output:
        run="results/runs/{scheme}/{case}/run.h5",
    priority: size_first()
    params:
        case=get_case_params,
        scheme=get_scheme_json,
        snapshots=config["numerics"]["snapshots"],
        history_every=config["numerics"]["history_every"],
        solver=SOLVER_HASH,
    log:
        "logs/simulate/{scheme}/{case}.log",
    benchmark:
        "benchmarks/simulate/{scheme}/{case}.tsv"
    threads: config["resources"]["threads_per_run"]
    resources:
        mem_mb=config["resources"]["mem_mb_per_run"],
        runtime=sph_runtime,
    conda:
        ENV
    script:
        "../scripts/simulate.py"


# The ParaView view of a run, a job of its own: changing the view's layout reruns no SPH run.
localrules:
    paraview,


rule paraview:
    input:
        "{folder}/run.h5",
    output:
        xdmf="{folder}/run.xdmf",  # open this one: fluid and walls at every snapshot
        heavy="{folder}/run.xdmf.h5",  # its 3-D positions, 3-component vectors and speed
    params:
        code=source_hash(("files/xdmf",)),
    log:
        "logs/paraview/{folder}.log",
    conda:
        ENV
    script:
        "../scripts/paraview.py"
