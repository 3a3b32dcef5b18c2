# The cavity initial-distribution study: `snakemake -j2 all`.
# Stages live in workflow/rules/*.smk, science in the sphcore package (see README.md).

from pathlib import Path

from snakemake.utils import min_version

min_version("9.0")


configfile: "config.yaml"


# where snakemake was started: relative config-file paths are relative to it
LAUNCH_DIR = Path.cwd()


# a study's outputs (results/, logs/, benchmarks/) below study.workdir: an ensemble or a
# sensitivity study never overwrites the default one
workdir: config.get("study", {}).get("workdir", ".")


include: "workflow/rules/common.smk"
include: "workflow/rules/reference.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/postprocess.smk"
include: "workflow/rules/animate.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/sensitivity.smk"


rule all:
    input:
        get_final_targets(),
    default_target: True
