# The CFD reference: a scikit-fem Stokes (or Navier-Stokes) solve of the cavity.


rule reference:
    output:
        REFERENCE_FILES,
    params:
        n_cells=config["reference"]["n_cells"],
        grading=config["reference"]["grading"],
        re=(
            SCHEME.reynolds if config["reference"]["navier_stokes"] else None
        ),
        grid_n=config["reference"]["grid_n"],
        line_n=config["reference"]["line_n"],
        length=config["physics"]["length"],
        speed=config["physics"]["lid_speed"],
        code=REFERENCE_HASH,
    priority: PRIORITY_REFERENCE
    log:
        "logs/reference/reference.log",
    benchmark:
        "benchmarks/reference/reference.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=10,
    conda:
        ENV
    script:
        "../scripts/reference.py"
