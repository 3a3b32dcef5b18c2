# Animations of the particles over a run's snapshots (GIF), and for the PDF report a strip of
# frames per scheme. Uses CASES, keys_of(), run_file() from common.smk.

ANIMATE_HASH = source_hash(("files/runs", "present/animate"))
ANIMATION = {
    "colour_by": config["postprocessing"]["animation_colour_by"],
    "fps": 4,
    "dpi": 80,
}
# the strip shows the three layouts at 60^2 (or the finest resolution when 60 is not studied)
STRIP_N = 60 if 60 in config["study"]["resolutions"] else max(config["study"]["resolutions"])


localrules:
    animate,
    animation_strip,


rule animate:
    input:
        run="results/runs/{scheme}/{case}/run.h5",
    output:
        gif=report(
            "results/animations/{scheme}/{case}.gif",
            caption="../report/animation.rst",
            category="Animations",
            subcategory="{scheme}",
        ),
    params:
        **ANIMATION,
        code=ANIMATE_HASH,
    priority: PRIORITY_ANIMATION
    log:
        "logs/animate/{scheme}/{case}.log",
    conda:
        ENV
    script:
        "../scripts/animate.py"


rule animation_strip:
    input:
        runs=lambda w: [
            run_file(k)
            for k in keys_of(w.scheme, regime_of(w))
            if CASES.loc[k, "n"] == STRIP_N and not CASES.loc[k, "relaxed"]
        ],
    output:
        strip=f"results/figures/{RD}{{scheme}}/particles_strip.png",
    params:
        colour_by=ANIMATION["colour_by"],
        instants=4,
        strip_dpi=160,
        code=ANIMATE_HASH,
    log:
        f"logs/animate/{RD}{{scheme}}/strip.log",
    conda:
        ENV
    script:
        "../scripts/animate.py"
