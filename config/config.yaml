# Global settings of the inclpv pipeline. Each system lives in its own file under
# config/systems/; the pipeline picks up every *.yaml there. Validated against
# workflow/schemas/config.schema.yaml.
systems_dir: config/systems
# example systems beyond the paper (several inputs and outputs, several scheduling
# variables): built by `snakemake --cores 2 examples`, not by the default target
examples_dir: config/examples
results_dir: results
# Local runs: start every job (but the notebooks) as a fork of one job server that has the
# stages' imports loaded, instead of a Python process of its own (a full replication on 2
# cores takes about two thirds of the time). false: one plain process per job. A cluster run
# (--profile workflow/profiles/slurm) always starts each job as its own process.
# One run without the server: snakemake --cores 2 --config job_server=False (capitalized:
# on its command line Snakemake reads True and False as booleans, true and false as text)
job_server: true

embedding:
  # Random states drawn in each system's state region to verify A(psi(x)) = df/dx and
  # f(x) = A_s(psi_s(x)) x numerically (besides the symbolic check).
  verify_samples: 2000
  # Largest admissible absolute residual of those identities, relative to the entry scale.
  verify_tolerance: 1.0e-9
  # Grid points per state dimension for the attained range of psi over the state region.
  range_grid: 2001
  # Gauss-Legendre nodes of the path integral rho(x, x*) where no closed form exists.
  quadrature_nodes: 16
  seed: 20211

synthesis:
  # auto: the LMIs are posed on the plant in balanced state units (a diagonal scaling,
  # undone in the controller) where that reduces the size of its data by a decade or more,
  # so that gamma does not depend on the units the plant is written in; balance: always;
  # none: on the plant as written
  scaling: auto
  # wall seconds that all the solves of one synthesis share: beyond, the design stops with an
  # error that says so instead of running on (null: no limit)
  time_limit: 900
  solver: CLARABEL
  # passed to the solver through cvxpy (Clarabel's option names); max_threads: 1 because
  # Clarabel's default (as many threads as cores) is slower on LMIs of this size and
  # oversubscribes the cores when two jobs run at once (0 restores it)
  solver_options: {tol_gap_abs: 1.0e-8, tol_gap_rel: 1.0e-8, tol_feas: 1.0e-8, max_iter: 200, max_threads: 1}
  # strictness margin of the LMIs when minimising gamma (scaled LMIs, see inclpv.design.synthesis)
  lmi_margin: 1.0e-8
  # a returned point counts only if no LMI is violated by more than this (relative eigenvalue)
  check_tolerance: 1.0e-7
  # the reconstructed closed loop must satisfy the bounded-real LMI to this (relative eigenvalue)
  reconstruction_tolerance: 1.0e-6
  # the first solve is re-posed in the coordinates of its point; then a re-solve only where the
  # last one moved gamma by more than improvement_tolerance (relative) and the solver called it
  # inaccurate or it was posed at a point more than 1 % away (inclpv.design.synthesis.refinement_reason);
  # at most max_refinements, and `patience` re-solves that improve gamma by less than that
  max_refinements: 8
  improvement_tolerance: 1.0e-5
  patience: 2
  # the delivered controller: gamma = (1 + backoff) gamma_opt, X and Y of least size with a
  # margin on the scaled LMIs and [[X, mu I], [mu I, Y]] >= 0 for mu = coupling_ratio
  backoff: 0.03
  backoff_margin: 1.0e-4
  coupling_ratio: 1.01
  conditioning_iterations: 3
  # when the controller step fails at (backoff, coupling_ratio): first the same X, Y with
  # bounded controller variables, then X, Y anew at each of these back-offs, each with each
  # coupling ratio, in this order; every attempt is recorded in the synthesis sidecar
  recovery:
    backoffs: [0.05, 0.08, 0.12, 0.2]
    coupling_ratios: [1.01, 1.1]
    # a solve the solver ends in error is re-solved with each of these option sets added, in
    # turn, until one returns a solution: Clarabel's KKT factorization can fail in its first
    # iterations on these LMIs, decided by the last bits of the data (which the CPU's BLAS
    # kernels set): more static regularization than its 1e-8, then shorter steps than its 0.99
    solver_retries: [{static_regularization_constant: 1.0e-7}, {max_step_fraction: 0.95}, {max_step_fraction: 0.9}]

analysis:
  # frozen-parameter grids over P (points per scheduling variable)
  frozen_grid: 41
  lti_grid: 21
  # with more than two scheduling variables the grids are the vertices of P plus this many
  # random points of P (tensor grids for one or two variables)
  sampled_points: 64
  seed: 20213
  # relative tolerance of the certified checks
  certificate_tolerance: 1.0e-6

simulation:
  # a stiff integrator: the loops have poles from about -1 to -1e4. CVODE:
  # SUNDIALS' variable-order BDF, stepping in C (scikit-sundae); or scipy's BDF, Radau or
  # LSODA (5-10x slower on these loops; RK45 takes minutes)
  method: CVODE
  rtol: 1.0e-8
  atol: 1.0e-10
  # rate of the logged signals, Hz
  output_rate: 100
  # a run that leaves the state region scaled by this factor about its centre stops there
  # and is recorded with status left_region (a diverging loop is a result, not a crash)
  divergence_bound: 10
  # a sampled-data run (the experiment twin): auto = the controller's exported C and the plant
  # compiled where a C compiler is found (inclpv.compile_loop), else the Python loop; python; compiled
  sampled_loop: auto

velocity:
  # the velocity-form controller (target `velocity`; docs/explanation/velocity-form.md): realized from the
  # incremental synthesis, scheduled on p = psi(x), no steady-state generator, no observer.
  # back-calculation anti-windup: eta' += gain * (sat(v) - v), v = u + W3 d_i the actuator's
  # pre-saturation command, 1/s (0: none)
  anti_windup_gain: 10.0
  # keep the terms -dBk/dt e and -dDk/dt e (computed from the true dx/dt: an idealization
  # that measures whether dropping them matters)
  rate_terms: false
  # the conditions on the frozen grid of P: A_k(p) Hurwitz, and the smallest singular value
  # of [A_k B_k; C_k D_k] relative to its largest at least this (integral action survives)
  dc_condition_tolerance: 1.0e-9

metrics:
  # settling band, relative to the step
  settling_band: 0.02
  # oscillation window: the last fraction of the horizon (and of each reference segment)
  oscillation_window: 0.3

figures:
  # width, height in inches; resolution of the PNGs
  size: [6.4, 4.6]
  dpi: 200
  font_size: 9

incremental_gain:
  # Empirical incremental L2-gain ||z - z~|| / ||w - w~|| (snakemake --cores 2 incremental_gain):
  # seeded random pairs per system and controller kind, five families in turn (two_masses:
  # two inputs and two outputs, every channel excited)
  systems: [duffing, disk, scorletti, two_masses]
  pairs: 20
  seed: 20212
  # Nelder-Mead evaluations of each of the worst-case searches (from the best random pair,
  # from the worst linearized rest point, and for the incremental loop relative to chi*);
  # 20 until the pairs moved to CVODE: the 40 take less time than the 20 did with LSODA
  search_evaluations: 40
  # the local search's first change of w: this fraction of the half ranges of r and d_i
  search_amplitude: 0.05
  # rest points (r, d_i) at which the closed loop is linearized: points along r and d_i
  operating_grid: [9, 3]
  # integrator of the pairs (both runs in one ODE, with its Jacobian): CVODE (SUNDIALS'
  # BDF; 1.7-3.4x faster than LSODA at rtol 1e-7 on these loops, ratios within 2.5e-8
  # (median) and 3.2e-6 (largest) of a rtol 1e-11 reference, LSODA's 7.1e-8 and 1.8e-6),
  # or scipy's LSODA, BDF (50x more steps near rest than LSODA) or Radau
  method: CVODE
  rtol: 1.0e-8
  atol: 1.0e-10

sweep:
  # snakemake --cores 2 sweep: the scenario's input disturbance d_i and reference levels
  # scaled by every pair of factors, for these systems and both controller kinds
  systems: [duffing, disk]
  scenario: disturbed
  disturbance_factors: {start: 0.0, stop: 2.0, count: 9}
  reference_factors: {start: 0.5, stop: 1.5, count: 3}
  # sweep points simulated by one job (one SLURM job on a cluster)
  points_per_job: 9

# Beyond the paper: fewer scheduling variables (inclpv.reduce_scheduling, principal components of
# the sampled psi): gamma, the embedding error and the vertex count against the number kept,
# for an example with four variables in each form. `snakemake --cores 2 scheduling_reduction`.
scheduling_reduction:
  system: friction_oscillator
  kinds: [incremental, standard]
  samples: 4096
  frozen_points: 40

# Beyond the paper: the sampling-time study (inclpv.control.sampled): each system's scenarios with the
# three controllers sampled at each Ts (the state measured exactly, so that only Ts varies;
# measurement: system for the system file's quantization and noise), the claims of Section V
# at each, and the frozen discrete gain against gamma.
# `snakemake --cores 2 sampling_study`; one job per system and Ts (SLURM: --profile workflow/profiles/slurm).
# `snakemake --cores 2 design_comparison` compares, at the same Ts and for those of the same systems
# with a sampled_design block, the continuous design discretized by each method, the pole-region
# design and the discrete-time design (method and measurement do not apply there).
sampling_study:
  systems: [duffing, disk, scorletti]
  sampling_times: [0.0005, 0.001, 0.002, 0.005, 0.01, 0.02]
  method: exact
  measurement: ideal
