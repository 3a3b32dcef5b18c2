# The Snakemake workflow catalog's description of this workflow (its "standardized usage").
usage:
  mandatory-flags:
    desc: >-
      Nothing beyond the defaults: `snakemake -j2 all` runs the whole study from config.yaml
      (see config/README.md for every key). On a cluster, `--profile profiles/slurm` with the
      account and partition filled in once.
    flags: ""
  software-stack-deployment:
    conda: true
    apptainer: false
    apptainer+conda: false
  report: true
