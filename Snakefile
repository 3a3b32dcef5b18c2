# The cavity initial-distribution study: `snakemake -j2 all`.
# Stages live in workflow/rules/*.smk, science in the sphcore package (see README.md).

from snakemake.utils import min_version

min_version("9.0")


configfile: "config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/reference.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/postprocess.smk"
include: "workflow/rules/report.smk"


rule all:
    input:
        get_final_targets(),
    default_target: True
