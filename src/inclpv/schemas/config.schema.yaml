$schema: "https://json-schema.org/draft/2020-12/schema"
title: inclpv global configuration (config/config.yaml)
type: object
additionalProperties: false
required: [systems_dir, results_dir, job_server, embedding, synthesis, analysis, simulation, velocity, metrics, figures,
           incremental_gain, sweep]
properties:
  systems_dir: {type: string, description: folder of the per-system YAML files}
  examples_dir:
    type: [string, "null"]
    description: folder of the example systems beyond the paper (snakemake examples; not in the default target)
  results_dir: {type: string, description: where the pipeline writes its artifacts}
  job_server:
    type: boolean
    description: >-
      local runs start every job as a fork of one job server with the stages' imports loaded
      (false: one process per job; a cluster run always uses one process per job)
  embedding:
    description: "numerical settings of the embedding stage"
    type: object
    additionalProperties: false
    required: [verify_samples, verify_tolerance, range_grid, quadrature_nodes, seed]
    properties:
      verify_samples: {type: integer, minimum: 10, description: "random states of the state region at which A(psi(x)) = df/dx (and f(x) = A_s(psi_s(x)) x) is checked numerically, besides the symbolic check"}
      verify_tolerance: {type: number, exclusiveMinimum: 0, description: "largest residual of those identities, relative to the entry scale"}
      range_grid: {type: integer, minimum: 3, description: "grid points per state for the range psi attains on the state region"}
      quadrature_nodes: {type: integer, minimum: 1, maximum: 200, description: "Gauss-Legendre nodes of the path integral rho(x, x*) where it has no closed form"}
      seed: {type: integer, minimum: 0, description: "seed of the random check points"}
  synthesis:
    description: "the polytopic L2-gain synthesis (solver, accuracy, back-off)"
    type: object
    additionalProperties: false
    required: [solver, solver_options, lmi_margin, check_tolerance, reconstruction_tolerance, max_refinements,
               improvement_tolerance, patience, backoff, backoff_margin, coupling_ratio,
               conditioning_iterations, recovery, scaling, time_limit]
    properties:
      scaling: {type: string, enum: [auto, balance, none], description: "auto: the LMIs are posed on the plant in balanced state units where that reduces the size of its data by a decade or more, so that gamma does not depend on the units chosen (in discrete time: the delta-operator matrices at Ts, wherever balancing reduces them at all); balance: always; none: on the plant as written"}
      time_limit: {type: [number, "null"], exclusiveMinimum: 0, description: "wall seconds that all the solves of one synthesis share; beyond, it stops with an error that says so (null: no limit)"}
      solver: {type: string, enum: [CLARABEL, SCS, CVXOPT, MOSEK], description: "the cvxpy solver of the LMIs (Clarabel: the others were not accurate on these LMIs)"}
      solver_options: {type: object, description: "options passed to the solver through cvxpy, by the solver's own names"}
      lmi_margin: {type: number, minimum: 0, description: "strictness margin of the scaled LMIs when minimising gamma (M >= margin I for M > 0)"}
      check_tolerance: {type: number, exclusiveMinimum: 0, description: "a returned point counts only if no LMI is violated by more than this (relative eigenvalue)"}
      reconstruction_tolerance: {type: number, exclusiveMinimum: 0, description: "the reconstructed closed loop must satisfy the bounded-real LMI to this (relative eigenvalue)"}
      max_refinements: {type: integer, minimum: 0, maximum: 50, description: "re-solves of the gamma minimisation, each in the state coordinates of the last point"}
      improvement_tolerance: {type: number, minimum: 0, description: "relative improvement of gamma below which a re-solve counts as no progress"}
      patience: {type: integer, minimum: 1, description: "re-solves without progress before the minimisation stops"}
      backoff: {type: number, minimum: 0, maximum: 1, description: "the delivered controller's gamma is (1 + backoff) gamma_opt"}
      backoff_margin: {type: number, exclusiveMinimum: 0, description: "margin on the scaled LMIs of the delivered controller's X and Y"}
      coupling_ratio: {type: number, minimum: 1, description: "mu of [[X, mu I], [mu I, Y]] >= 0 for the delivered X and Y (their conditioning)"}
      conditioning_iterations: {type: integer, minimum: 1, maximum: 20, description: "rounds of the step that minimises the size of X and Y"}
      recovery:
        description: >
          what the controller step tries when it fails at (backoff, coupling_ratio): the same X, Y with
          bounded controller variables, then these back-offs, each with these coupling ratios
        type: object
        additionalProperties: false
        required: [backoffs, coupling_ratios, solver_retries]
        properties:
          backoffs: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 1}, description: "larger back-offs tried in turn when the controller step fails"}
          coupling_ratios: {type: array, minItems: 1, items: {type: number, minimum: 1}, description: "coupling ratios tried at each of those back-offs"}
          solver_retries: {type: array, items: {type: object}, description: "option sets added in turn to re-solve a solve the solver ended in error (Clarabel's KKT factorization can fail in its first iterations)"}
  analysis:
    description: "the independent certificates and frozen-parameter grids"
    type: object
    additionalProperties: false
    required: [frozen_grid, lti_grid, certificate_tolerance, sampled_points, seed]
    properties:
      frozen_grid: {type: integer, minimum: 2, description: "points per scheduling variable of the frozen closed-loop H-infinity grid over P"}
      lti_grid: {type: integer, minimum: 2, description: "points per scheduling variable of the frozen LTI lower bound (hinfsyn) grid over P"}
      sampled_points:
        type: integer
        minimum: 1
        description: with more than two scheduling variables, random points of P (besides its vertices) per grid
      seed: {type: integer, description: "seed of the random points of P"}
      certificate_tolerance: {type: number, exclusiveMinimum: 0, description: "relative tolerance of the certified checks and of the certificate's re-solves"}
  simulation:
    description: "the closed-loop integrator"
    type: object
    additionalProperties: false
    required: [method, rtol, atol, output_rate, divergence_bound]
    properties:
      method: {type: string, enum: [CVODE, BDF, Radau, LSODA, RK45, DOP853], description: "CVODE (SUNDIALS' variable-order BDF, through scikit-sundae) or one of scipy's integrators"}
      rtol: {type: number, exclusiveMinimum: 0, description: "relative tolerance of the integrator"}
      atol: {type: number, exclusiveMinimum: 0, description: "absolute tolerance of the integrator"}
      output_rate: {type: number, exclusiveMinimum: 0, description: "rate of the logged signals, Hz"}
      divergence_bound:
        type: number
        exclusiveMinimum: 1
        description: a run stops as left_region when a plant state leaves the state region scaled by this about its centre
      sampled_loop: {type: string, enum: [auto, python, compiled], description: "a sampled-data run: compiled where a C compiler is found (auto), always the Python loop, or compiled or an error"}
  velocity:
    description: "the velocity-form controller (target velocity)"
    type: object
    additionalProperties: false
    required: [anti_windup_gain, rate_terms, dc_condition_tolerance]
    properties:
      anti_windup_gain: {type: number, minimum: 0, description: back-calculation gain of the velocity controller, 1/s}
      rate_terms: {type: boolean, description: keep the -dBk/dt e and -dDk/dt e terms}
      dc_condition_tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "the smallest singular value of [A_k B_k; C_k D_k] relative to its largest must be at least this on the frozen grid"}
  metrics:
    description: "the metrics of the runs"
    type: object
    additionalProperties: false
    required: [settling_band, oscillation_window]
    properties:
      settling_band: {type: number, exclusiveMinimum: 0, maximum: 1, description: "settling band, relative to the step"}
      oscillation_window: {type: number, exclusiveMinimum: 0, maximum: 1, description: "oscillation window: the last fraction of the horizon and of each reference segment"}
  figures:
    description: "the figures"
    type: object
    additionalProperties: false
    required: [size, dpi, font_size]
    properties:
      size: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 2, maxItems: 2, description: "width and height, inches"}
      dpi: {type: integer, minimum: 50, maximum: 1200, description: "resolution of the PNGs"}
      font_size: {type: number, minimum: 4, maximum: 30, description: "font size, points"}
  incremental_gain:
    description: the empirical incremental-gain measurement (snakemake target incremental_gain)
    type: object
    additionalProperties: false
    required: [systems, pairs, seed, search_evaluations, search_amplitude, operating_grid, method, rtol, atol]
    properties:
      systems: {type: array, items: {type: string}, minItems: 1,
                description: the systems measured (each needs an incremental_gain section)}
      pairs: {type: integer, minimum: 1, description: random pairs per system and controller kind}
      seed: {type: integer, minimum: 0, description: "seed of the random pairs"}
      search_evaluations: {type: integer, minimum: 0, description: pair evaluations of each of the two searches}
      search_amplitude: {type: number, exclusiveMinimum: 0, maximum: 1,
                         description: size of the local search's start change of w, relative to the ranges}
      operating_grid:
        description: rest points (r, d_i) at which the loop is linearized, points per axis
        type: array
        items: {type: integer, minimum: 1}
        minItems: 2
        maxItems: 2
      method: {type: string, enum: [CVODE, LSODA, BDF, Radau], description: "integrator of the pairs (both runs in one ODE, with its Jacobian)"}
      rtol: {type: number, exclusiveMinimum: 0, description: "relative tolerance of the pairs' integrator"}
      atol: {type: number, exclusiveMinimum: 0, description: "absolute tolerance of the pairs' integrator"}
  sweep:
    description: the disturbance/reference sweep (snakemake target sweep)
    type: object
    additionalProperties: false
    required: [systems, scenario, disturbance_factors, reference_factors, points_per_job]
    properties:
      systems: {type: array, items: {type: string}, minItems: 1, description: "the systems swept (each needs the sweep's scenario)"}
      scenario: {type: string, description: the scenario whose disturbance and reference are scaled}
      disturbance_factors: {$ref: "#/$defs/range", description: "the factors of the scenario's input disturbance"}
      reference_factors: {$ref: "#/$defs/range", description: "the factors of the scenario's reference levels"}
      points_per_job: {type: integer, minimum: 1, description: sweep points simulated by one job}
  sampling_study:
    description: "the sampling-time study (snakemake target sampling_study): each system's scenarios with the three controllers sampled at each Ts, one job per system and Ts"
    type: object
    additionalProperties: false
    required: [systems, sampling_times]
    properties:
      systems: {type: array, items: {type: string}, minItems: 1, description: "the systems studied (of systems_dir)"}
      sampling_times:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        description: "the sampling times, s"
      method: {enum: [exact, tustin, euler], description: "the controllers' discretization (default exact)"}
      measurement: {enum: [ideal, system], description: "ideal: the state measured exactly (default), so that only Ts varies; system: the system file's sampling resolution and noise"}
  scheduling_reduction:
    description: "fewer scheduling variables by principal components (snakemake target scheduling_reduction)"
    type: object
    additionalProperties: false
    required: [system, kinds]
    properties:
      system: {type: string, description: "the system reduced (of systems_dir or examples_dir)"}
      kinds:
        type: array
        minItems: 1
        items: {enum: [standard, incremental]}
        description: the embeddings reduced
      samples: {type: integer, minimum: 16, description: "states sampled on the region for the components (default 4096)"}
      frozen_points: {type: integer, minimum: 1, description: "states of the region at which each design is frozen on the full model (default 40)"}
$defs:
  range:
    description: "factors start + k (stop - start) / (count - 1), k = 0 .. count - 1, times the scenario's value"
    type: object
    additionalProperties: false
    required: [start, stop, count]
    properties:
      start: {type: number, description: "the first factor"}
      stop: {type: number, description: "the last factor"}
      count: {type: integer, minimum: 1, description: "how many factors"}
