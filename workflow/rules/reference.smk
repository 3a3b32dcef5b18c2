# The CFD reference: a scikit-fem Stokes (or Navier-Stokes) solve of the cavity, one per regime.


rule reference:
    output:
        [f"results/reference/{RD}{name}" for name in REFERENCE_NAMES],
    params:
        n_cells=config["reference"]["n_cells"],
        grading=config["reference"]["grading"],
        # Navier-Stokes above Re = 1 (or at any Re when reference.navier_stokes), else Stokes
        re=lambda w: (
            REGIMES[regime_of(w)].reynolds
            if config["reference"]["navier_stokes"] or REGIMES[regime_of(w)].navier_stokes
            else None
        ),
        grid_n=config["reference"]["grid_n"],
        line_n=config["reference"]["line_n"],
        length=config["physics"]["length"],
        speed=config["physics"]["lid_speed"],
        code=REFERENCE_HASH,
    priority: PRIORITY_REFERENCE
    log:
        f"logs/reference/{RD}reference.log",
    benchmark:
        f"benchmarks/reference/{RD}reference.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=10,
    conda:
        ENV
    script:
        "../scripts/reference.py"
