# Beyond the paper's regime: the long run at Re = 1 (four times the paper's 0.15 s) and Re = 100
# to t = 10 L/U, every scheme, the three layouts at 20^2 ... 80^2 and the relaxed and packed
# random 60^2, one seed; written below regimes/ so it never overwrites the default results.
#   snakemake -j2 all --configfile config/regimes.yaml          (this machine)
#   snakemake --profile profiles/slurm all --configfile config/regimes.yaml   (a cluster)
# Everything not set here comes from config.yaml. results/report/summary.html opens on the
# regimes side by side and links each regime's full report.
study:
  workdir: regimes
  schemes: [paper, tvf, delta]
  seeds: [1]
  on_divergence: record    # a run that leaves the cavity over a long horizon is an outcome
  regimes:
    - {name: re1_long, reynolds: 1, t_end: 0.6}     # t = 0.6 L/U (L/U = 1 s)
    - {name: re100, reynolds: 100, t_end: 10.0}     # t = 10 L/U; paper's dt from its limits
postprocessing:
  animations: false        # 84 runs: no GIF of each
