# The ensemble study: the default study with 10 seeds for the disordered layouts, every
# scheme, written below ensemble/ so it never overwrites the default results.
#   snakemake -j2 all --configfile config/ensemble.yaml          (this machine)
#   snakemake --profile profiles/slurm all --configfile config/ensemble.yaml   (a cluster)
# Everything not set here comes from config.yaml.
study:
  workdir: ensemble
  schemes: [paper, tvf, delta]
  seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
  on_divergence: record    # a diverged run is an outcome: counted, with its rate per case
relaxation:
  cases: [random_60]       # one relaxed twin per seed
postprocessing:
  animations: false        # 282 runs: no GIF of each
packing:
  cases: []                # the packed start is a single-seed comparison of the default study
