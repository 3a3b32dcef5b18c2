$schema: "https://json-schema.org/draft/2020-12/schema"
title: Configuration of the cavity initial-distribution study
description: >
  Every key of config.yaml. Defaults are the paper's values; SI units unless said otherwise.
type: object
additionalProperties: false
required: [study, physics]

definitions:
  positive_number: {type: number, exclusiveMinimum: 0}
  case_key:
    type: string
    pattern: "^(regular|pseudorandom|random)_[0-9]+$"

properties:
  study:
    type: object
    additionalProperties: false
    properties:
      distributions:
        description: initial fluid layouts
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string, enum: [regular, pseudorandom, random]}
        default: [regular, pseudorandom, random]
      resolutions:
        description: fluid particles per side (n x n in all)
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 2, maximum: 1000}
        default: [20, 40, 60, 80]
      seeds:
        description: random seeds; pseudorandom and random cases run once per seed
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 0}
        default: [1]
      jitter:
        description: pseudo-random shift per coordinate, fraction of the spacing L/n
        type: number
        minimum: 0
        exclusiveMaximum: 1
        default: 0.3
      boundary:
        description: pseudo-random shifts beyond L/(2n) of a wall mirrored back (reflect) or kept
        type: string
        enum: [reflect, none]
        default: reflect
      workdir:
        description: "folder below which this study's results/, logs/ and benchmarks/ go (. = the checkout)"
        type: string
        default: "."
      schemes:
        description: "SPH schemes the study runs: paper (the paper's solver), tvf (transport-velocity SPH) and delta (delta-SPH without shifting)"
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string, enum: [paper, tvf, delta]}
        default: [paper, tvf, delta]
      regimes:
        description: >
          flow regimes the study runs, each a Reynolds number Re = rho0 U L / eta (null: the
          physics block's; the viscosity follows from it) and an end time t_end [s] (null: each
          scheme's configured end), optionally a name (default re{Re}[_t{t_end}]) and numerics
          per scheme that replace numerics.<scheme> in this regime. One regime: the study as
          configured; several: case ids and paths carry the regime's name, every table a
          regime column. Outside the physics block's Re, paper's dt comes from its limits.
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          properties:
            name: {description: "the regime's name in case ids and paths", type: string, pattern: "^[A-Za-z][A-Za-z0-9.-]*(_[A-Za-z0-9.-]+)*$"}
            reynolds: {description: "Re = rho0 U L / eta (null: the physics block's)", oneOf: [{type: "null"}, {$ref: "#/definitions/positive_number"}]}
            t_end: {description: "end time of every run [s] (null: each scheme's configured steps or t_end)", oneOf: [{type: "null"}, {$ref: "#/definitions/positive_number"}]}
            numerics:
              description: "numerics.<scheme> keys replaced in this regime"
              type: object
              additionalProperties: false
              properties:
                paper: {type: object}
                tvf: {type: object}
                delta: {type: object}
        default: [{}]
      on_divergence:
        description: >
          a diverged run stops the workflow (fail; its last state kept as run.diverged.h5) or is
          recorded as run.h5 with status "diverged" (record): counted in the tables (divergence
          rate per case) and as lower quality in claim 4, left out of the error statistics
        type: string
        enum: [fail, record]
        default: fail
  physics:
    type: object
    additionalProperties: false
    properties:
      length: {description: "cavity side L [m]", $ref: "#/definitions/positive_number", default: 1.0e-3}
      lid_speed: {description: "lid velocity U [m/s]", $ref: "#/definitions/positive_number", default: 1.0e-3}
      rho0: {description: "reference density [kg/m^3]", $ref: "#/definitions/positive_number", default: 1000.0}
      eta: {description: "dynamic viscosity [Pa s]", $ref: "#/definitions/positive_number", default: 1.0e-3}
  numerics:
    type: object
    additionalProperties: false
    default: {}
    properties:
      snapshots: {description: "equally spaced snapshots stored per run (the last at the end; 0 for none)", type: integer, minimum: 0, default: 10}
      history_every: {description: "time-history interval [steps]", type: integer, minimum: 1, default: 1}
      paper:
        description: the paper's scheme (docs/schemes/paper.md)
        type: object
        additionalProperties: false
        default: {}
        properties:
          sound_speed: {description: "c in p = c^2 rho [m/s]", $ref: "#/definitions/positive_number", default: 0.01}
          dt: {description: "time step [s]", $ref: "#/definitions/positive_number", default: 2.0e-5}
          steps: {description: number of time steps, type: integer, minimum: 1, default: 7500}
          t_end: {description: "end time [s]; when set, steps = ceil(t_end/dt) (null: use steps)", anyOf: [{$ref: "#/definitions/positive_number"}, {type: "null"}], default: null}
          h_factor: {description: smoothing length in units of the spacing L/n, $ref: "#/definitions/positive_number", default: 1.0}
          xsph_eps: {description: "XSPH coefficient, added once per step (not times dt)", type: number, minimum: 0, exclusiveMaximum: 1, default: 0.3}
          wall_r0_factor: {description: Lennard-Jones wall cut-off r0 in units of the spacing, $ref: "#/definitions/positive_number", default: 0.5}
          wall_strength: {description: "D of the wall force [m^2/s^2]", type: number, minimum: 0, default: 1.0e-2}
          wall_p1: {description: repulsive exponent of the wall force, type: integer, minimum: 1, default: 12}
          wall_p2: {description: attractive exponent of the wall force, type: integer, minimum: 1, default: 4}
          e0: {description: "initial specific internal energy [J/kg] (feeds back into nothing)", type: number, default: 357.1}
          kernel: {description: smoothing kernel, type: string, enum: [cubic_spline], default: cubic_spline}
      tvf:
        description: transport-velocity SPH with generalised walls (docs/schemes/tvf.md)
        type: object
        additionalProperties: false
        default: {}
        properties:
          sound_speed: {description: "c0 [m/s]; auto = 10 U max(1, sqrt(n/Re))", anyOf: [{$ref: "#/definitions/positive_number"}, {const: auto}], default: auto}
          background_pressure: {description: "p_b [Pa]; auto = rho0 c0^2", anyOf: [{$ref: "#/definitions/positive_number"}, {const: auto}], default: auto}
          dt: {description: "time step [s]; auto = min(0.25 h/(c0 + U), 0.125 h^2/nu)", anyOf: [{$ref: "#/definitions/positive_number"}, {const: auto}], default: auto}
          t_end: {description: "end time [s] (the paper's 7500 x 2e-5 s)", $ref: "#/definitions/positive_number", default: 0.15}
          steps: {description: "time steps replacing ceil(t_end/dt) (null: from t_end)", anyOf: [{type: integer, minimum: 1}, {type: "null"}], default: null}
          h_factor: {description: smoothing length in units of the spacing L/n, $ref: "#/definitions/positive_number", default: 1.0}
          viscous_eps: {description: "regularisation 0.01 h^2 of r^2 in the viscous term, in h^2", $ref: "#/definitions/positive_number", default: 0.01}
          kernel: {description: smoothing kernel, type: string, enum: [quintic_spline], default: quintic_spline}
      delta:
        description: "delta-SPH: continuity density with density diffusion, Wendland C2, symplectic stepping, generalised walls (docs/schemes/delta.md)"
        type: object
        additionalProperties: false
        default: {}
        properties:
          sound_speed: {description: "c0 [m/s]; auto = 10 U max(1, sqrt(n/Re))", anyOf: [{$ref: "#/definitions/positive_number"}, {const: auto}], default: auto}
          dt: {description: "time step [s]; auto = min(0.25 h/(c0 + U), 0.125 h^2/nu) with h = h_factor L/n", anyOf: [{$ref: "#/definitions/positive_number"}, {const: auto}], default: auto}
          t_end: {description: "end time [s] (the paper's 7500 x 2e-5 s)", $ref: "#/definitions/positive_number", default: 0.15}
          steps: {description: "time steps replacing ceil(t_end/dt) (null: from t_end)", anyOf: [{type: integer, minimum: 1}, {type: "null"}], default: null}
          h_factor: {description: smoothing length in units of the spacing L/n, $ref: "#/definitions/positive_number", default: 1.5}
          delta: {description: "density-diffusion coefficient delta of the Molteni-Colagrossi term", type: number, minimum: 0, default: 0.1}
          viscous_eps: {description: "regularisation 0.01 h^2 of r^2 in the viscous term, in h^2", $ref: "#/definitions/positive_number", default: 0.01}
          kernel: {description: smoothing kernel, type: string, enum: [wendland_c2], default: wendland_c2}
  resources:
    type: object
    additionalProperties: false
    default: {}
    properties:
      threads_per_run: {description: "Numba threads per SPH run, relaxation and packing", type: integer, minimum: 1, default: 1}
      mem_mb_per_run: {description: "memory per SPH job [MB]", type: integer, minimum: 100, default: 1000}
      runtime_min_per_run: {description: "wall time per SPH job [min]", type: integer, minimum: 1, default: 30}
      checkpoint_every: {description: "steps (packing: iterations) between an SPH job's checkpoints; a killed job resumes from the last with the same bits", type: integer, minimum: 1, default: 2000}
  relaxation:
    type: object
    additionalProperties: false
    default: {}
    properties:
      cases:
        description: "{distribution}_{n} cases of the study that get a pre-relaxed twin"
        type: array
        uniqueItems: true
        items: {$ref: "#/definitions/case_key"}
        default: [random_60]
      ke_fraction: {description: stop when kinetic energy < this fraction of its peak, type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 1.0e-6}
      min_steps: {description: fewest relaxation steps, type: integer, minimum: 1, default: 200}
      max_steps: {description: most relaxation steps, type: integer, minimum: 1, default: 40000}
  packing:
    type: object
    additionalProperties: false
    default: {}
    properties:
      cases:
        description: "{distribution}_{n} cases of the study that get a packed twin (residual descent on the kernel-gradient sum, each scheme's kernel and walls)"
        type: array
        uniqueItems: true
        items: {$ref: "#/definitions/case_key"}
        default: [random_60]
      tolerance: {description: "stop when the largest move of an iteration is below this, in units of h", type: number, exclusiveMinimum: 0, default: 1.0e-4}
      max_iterations: {description: "cap on the descent iterations (reported when reached)", type: integer, minimum: 1, default: 20000}
  sensitivity:
    type: object
    additionalProperties: false
    default: {}
    properties:
      variants:
        description: "variants run by `snakemake sensitivity`: paper dt_half, dt_half_xsph_half; tvf and delta c0_half, c0_double"
        type: array
        uniqueItems: true
        items: {type: string, enum: [dt_half, dt_half_xsph_half, c0_half, c0_double]}
        default: [dt_half, dt_half_xsph_half, c0_half, c0_double]
      distributions:
        description: layouts of the sensitivity runs
        type: array
        uniqueItems: true
        items: {type: string, enum: [regular, pseudorandom, random]}
        default: [regular, random]
      resolutions:
        description: resolutions of the sensitivity runs (must be in study.resolutions)
        type: array
        uniqueItems: true
        items: {type: integer, minimum: 2}
        default: [60, 80]
  reference:
    type: object
    additionalProperties: false
    default: {}
    properties:
      n_cells: {description: graded cells per side of the reference mesh, type: integer, minimum: 2, default: 128}
      grading: {description: tanh grading toward the walls (0 uniform), type: number, minimum: 0, default: 3.0}
      navier_stokes: {description: steady Navier-Stokes at the configured Re instead of Stokes, type: boolean, default: false}
      grid_n: {description: stored sample grid points per side, type: integer, minimum: 3, default: 201}
      line_n: {description: points per stored centreline, type: integer, minimum: 3, default: 101}
  postprocessing:
    type: object
    additionalProperties: false
    default: {}
    properties:
      grid_n: {description: interpolation grid points per side, type: integer, minimum: 2, default: 50}
      average_last: {description: average the last k snapshots, type: integer, minimum: 1, default: 1}
      rel_floor: {description: "relative error masked where |u_ref| < rel_floor U", type: number, exclusiveMinimum: 0, default: 0.01}
      kernel_sum_min: {description: mask grid points whose Shepard sum is below this, type: number, minimum: 0, default: 0.5}
      band_halfwidth: {description: "particle band half-width around a centreline [L/n]", type: number, exclusiveMinimum: 0, default: 0.5}
      profile_points: {description: interpolated centreline points, type: integer, minimum: 3, default: 101}
      noise_fit_degree: {description: Legendre degree along the line of the smooth fit behind the noise measure, type: integer, minimum: 1, default: 8}
      noise_cross_degree: {description: degree of the across-band term of that fit (-1 none), type: integer, minimum: -1, default: 4}
      claim_min_n: {description: "claims 1, 2 and 6 use only resolutions n >= this (the paper discards 20^2)", type: integer, minimum: 2, default: 40}
      claim_fine_n: {description: "smallest n that counts as fine in claim 6", type: integer, minimum: 2, default: 60}
      claim_order_ratio: {description: "noisier means a noise ratio above this (claims 1, 2)", type: number, exclusiveMinimum: 0, default: 1.0}
      claim_clear_ratio: {description: "clearly means a ratio above this: a clearly larger error (claim 3), a clearly best case on one seed (claim 6: within this margin the cases tie)", type: number, exclusiveMinimum: 0, default: 1.2}
      claim_worse_ratio: {description: "lower quality means an error ratio above this (claim 4)", type: number, exclusiveMinimum: 0, default: 1.05}
      claim_improvement: {description: "relative error reduction that counts as an improvement (claim 5)", type: number, minimum: 0, default: 0.10}
      spin_up_s: {description: "claims are judged at every stored instant from this time on [s]", type: number, minimum: 0, default: 0.05}
      claim_average_last: {description: "the main verdicts use the metrics averaged over the last k stored instants", type: integer, minimum: 1, default: 3}
      steady_tolerance: {description: "a case is steady when its kinetic energy and its error change by less than this fraction over the last third of the run", type: number, exclusiveMinimum: 0, default: 0.05}
      corner_radius: {description: "lid-corner regions left out of one error measure, in units of L", type: number, exclusiveMinimum: 0, default: 0.1}
      hot_speed: {description: "run health: a run whose fastest particle ends above this [U] is an artefact, and the claims resting on it are named", type: number, exclusiveMinimum: 0, default: 2.0}
      noise_floor_margin: {description: "a case's noise within this factor of its noise floor (the fit applied to the reference) is a bound, not a measurement: a comparison it cannot decide is 'not testable'", type: number, exclusiveMinimum: 0, default: 2.0}
      dpi: {description: PNG resolution, type: integer, minimum: 50, default: 200}
      animations: {description: "make a particle animation of every run (and frame strips for the report)", type: boolean, default: true}
      animation_colour_by: {description: "particle colour in the animations: bands of initial rows (stripes), the initial row (row) or |v|/U (speed)", type: string, enum: [stripes, row, speed], default: stripes}
  report:
    type: object
    additionalProperties: false
    default: {}
    properties:
      title: {description: report title, type: string, default: "Regular or random: what the SPH initial particle distribution changes"}
      significant_digits: {description: significant digits of numbers in tables, type: integer, minimum: 3, maximum: 6, default: 4}
      best_rules:
        description: "metric-name substring -> which value is best (min, max or absmin = closest to 0)"
        type: object
        additionalProperties: {type: string, enum: [min, max, absmin]}
        default: {error: min, noise: min, drift: absmin}
      captions:
        description: figure name -> caption replacing the built-in one
        type: object
        additionalProperties: {type: string}
        default: {}
      benchmarks_dir: {description: directory of Snakemake benchmark files read for timings, type: string, default: benchmarks}
