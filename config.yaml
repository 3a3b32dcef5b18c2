# The study of Young et al., "Regular or random: a discussion on SPH initial particle
# distribution": a lid-driven cavity at Re = 1 from three initial layouts at four resolutions.
# Every key is validated by workflow/schemas/config.schema.yaml (types, ranges, defaults).
# Changing a value reruns exactly the jobs that depend on it.

study:
  distributions: [regular, pseudorandom, random]   # initial fluid layouts
  resolutions: [20, 40, 60, 80]                    # fluid particles per side (n x n in all)
  schemes: [paper, tvf, delta]  # SPH schemes: paper (the paper's solver), tvf (transport-
                           # velocity SPH, regularises the particles), delta (delta-SPH, does not)
  seeds: [1]               # one run per seed for pseudorandom/random (ids get _s{seed} if > 1)
  jitter: 0.3              # pseudo-random shift per coordinate, fraction of the spacing L/n
  boundary: reflect        # pseudo-random shifts mirrored to keep L/(2n) off the walls ("none":
                           # the literal reading, whose boundary rows explode in step 1)
  on_divergence: fail      # a diverged run: fail (stop, keep run.diverged.h5) or record (keep
                           # run.h5 with status "diverged"; tables count its rate, claim 4 counts
                           # it as lower quality, error statistics and figures leave it out)

physics:                   # SI units; shared by every scheme
  length: 1.0e-3           # cavity side L [m]
  lid_speed: 1.0e-3        # lid velocity U [m/s]
  rho0: 1000.0             # density [kg/m^3]
  eta: 1.0e-3              # dynamic viscosity [Pa s]  (Re = rho0 U L / eta = 1)

numerics:
  snapshots: 10            # equally spaced snapshots (x, v, rho, p) stored per run, the last at
                           # the end (0: none)
  history_every: 1         # time-history sampling [steps]
  paper:                   # the book's shear-cavity solver as docs/schemes/paper.md states it
    sound_speed: 0.01      # c in p = c^2 rho [m/s] (no reference pressure: a uniform 0.1 Pa)
    dt: 2.0e-5             # time step [s]
    steps: 7500            # time steps (t_end = steps * dt = 0.15 s) ...
    t_end: null            # ... or an end time [s], steps = ceil(t_end / dt)
    h_factor: 1.0          # smoothing length h in units of the spacing L/n
    xsph_eps: 0.3          # XSPH coefficient, added once per step (not times dt)
    wall_r0_factor: 0.5    # Lennard-Jones wall cut-off r0 in units of the spacing
    wall_strength: 1.0e-2  # D of the wall force [m^2/s^2]
    wall_p1: 12            # repulsive exponent
    wall_p2: 4             # attractive exponent
    e0: 357.1              # initial specific internal energy [J/kg] (fed back into nothing)
    kernel: cubic_spline   # support 2h
  tvf:                     # transport-velocity SPH with generalised walls (Adami et al. 2012/13)
    sound_speed: auto      # c0 [m/s]; auto = 10 U max(1, sqrt(n/Re)): 45U..89U for 20^2..80^2
    background_pressure: auto  # p_b [Pa]; auto = rho0 c0^2
    dt: auto               # [s]; auto = min(0.25 h/(c0 + U), 0.125 h^2/nu): 2.7e-4..1.95e-5 s
    t_end: 0.15            # end time [s], the paper's 7500 x 2e-5 s
    steps: null            # or a number of steps replacing ceil(t_end / dt)
    h_factor: 1.0          # smoothing length h in units of the spacing L/n
    viscous_eps: 0.01      # the 0.01 h^2 regularising r^2 in the viscous term [h^2]
    kernel: quintic_spline # support 3h
  delta:                   # δ-SPH as most SPH users run it (docs/schemes/delta.md): continuity
                           # density from rho0, density diffusion, no shifting or XSPH
    sound_speed: auto      # c0 [m/s]; auto = 10 U max(1, sqrt(n/Re)): 45U..89U for 20^2..80^2
    dt: auto               # [s]; auto = min(0.25 h/(c0 + U), 0.125 h^2/nu), h = 1.5 L/n
    t_end: 0.15            # end time [s], the paper's 7500 x 2e-5 s
    steps: null            # or a number of steps replacing ceil(t_end / dt)
    h_factor: 1.5          # smoothing length h in units of the spacing L/n (support 2h = 3 L/n)
    delta: 0.1             # density-diffusion coefficient (Molteni & Colagrossi)
    viscous_eps: 0.01      # the 0.01 h^2 regularising r^2 in the viscous term [h^2]
    kernel: wendland_c2    # support 2h

resources:
  threads_per_run: 1       # Numba threads per SPH run, relaxation and packing (-j2: two at once)
  mem_mb_per_run: 1000     # memory requested per SPH job [MB] (cluster profiles)
  runtime_min_per_run: 30  # wall time requested per SPH job [min] (cluster profiles)
  checkpoint_every: 2000   # save an SPH job's state every this many steps (packing: iterations);
                           # a killed job resumes from it with the same bits (changes no result)

relaxation:                # the paper's "allowed to reach equilibrium" 60^2 random start
  cases: [random_60]       # {distribution}_{n} of the study that get a _relaxed twin (each scheme)
  ke_fraction: 1.0e-6      # stop once kinetic energy < ke_fraction * its peak ...
  min_steps: 200           # ... but not before this many steps
  max_steps: 40000         # ... and at the latest after this many steps

packing:                   # packed starts, as modern SPH prepares a layout (cavity/packing.py)
  cases: [random_60]       # {distribution}_{n} that get a _packed twin (each scheme), from
                           # the same random layout, moved by residual descent on the
                           # kernel-gradient sum with the scheme's kernel and walls
  tolerance: 1.0e-4        # stop once the largest move of an iteration is below this [h]
  max_iterations: 20000    # ... or at this cap (reported in packed.h5)

sensitivity:               # `snakemake -j2 sensitivity` (not part of all): results/sensitivity/;
                           # once its table exists, `all` adds it to the report (make sensitivity)
  variants: [dt_half, dt_half_xsph_half, c0_half, c0_double]   # paper: dt/2 (XSPH as is), dt/2
                           # with eps_X/2; tvf and delta: c0 x0.5 and x2 around auto
  distributions: [regular, random]
  resolutions: [60, 80]

reference:                 # scikit-fem Stokes solve, Taylor-Hood P2/P1
  n_cells: 128             # graded tensor cells per side (each split into four triangles)
  grading: 3.0             # tanh stretching toward the walls (0: uniform)
  navier_stokes: false     # true: steady Navier-Stokes at the configured Re instead of Stokes
  grid_n: 201              # stored uniform sample grid per side (walls included)
  line_n: 101              # points per centreline profile (ends included)

postprocessing:
  grid_n: 50               # interpolation grid points per side (cell-centred)
  average_last: 1          # average the last k snapshots (1 = final state, as the paper)
  rel_floor: 0.01          # relative error masked where |u_ref| < rel_floor * U
  kernel_sum_min: 0.5      # mask grid points whose Shepard sum sum_j V_j W_j is below this
  band_halfwidth: 0.5      # particle band around a centreline, in units of the spacing L/n
  profile_points: 101      # interpolated centreline points (ends included)
  noise_fit_degree: 8      # Legendre degree along the line of the smooth fit behind the noise
  noise_cross_degree: 4    # degree of its term across the particle band (-1: none)
  claim_min_n: 40          # claims 1, 2, 6 use only n >= this (the paper discards 20^2)
  claim_fine_n: 60         # smallest n that counts as "fine" (claim 6)
  claim_order_ratio: 1.0   # "noisier": noise ratio above this (claims 1, 2)
  claim_clear_ratio: 1.2   # "clearly": a ratio above this (claim 3; one seed in claim 6)
  claim_worse_ratio: 1.05  # "lowers the quality": error ratio above this (claim 4)
  claim_improvement: 0.10  # relaxed error lower by more than this fraction = improvement (claim 5)
  spin_up_s: 0.05          # claims are judged at every stored instant from this time on [s]
  claim_average_last: 3    # main verdicts: metrics averaged over the last 3 instants
  steady_tolerance: 0.05   # steady: KE and error change < 5 % over the last third of the run
  corner_radius: 0.1       # lid-corner regions (within 0.1 L of a top corner) left out of one
                           # error measure
  hot_speed: 2.0           # a run ending with a particle faster than this [U] is an artefact
                           # (run health: the claims resting on it are named)
  noise_floor_margin: 2.0  # a noise within this factor of its fit floor is a bound only
  dpi: 200                 # PNG resolution of the figures
  animations: true         # a GIF of the particles of every run, frame strips for the report
  animation_colour_by: stripes  # animations: bands of initial rows (stripes), row, or speed

report:
  title: "Regular or random: what the SPH initial particle distribution changes"
  significant_digits: 4    # significant digits of numbers in the report's tables
  best_rules:              # metric-name substring -> best value: min, max or absmin (closest to 0)
    error: min
    noise: min
    drift: absmin
  captions: {}             # figure name -> caption replacing the built-in one
  benchmarks_dir: benchmarks   # Snakemake benchmark files read for the performance section
