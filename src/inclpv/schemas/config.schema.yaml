$schema: "https://json-schema.org/draft/2020-12/schema"
title: inclpv global configuration (config/config.yaml)
type: object
additionalProperties: false
required: [systems_dir, results_dir, embedding, synthesis, analysis, simulation, velocity, metrics, figures,
           incremental_gain, sweep]
properties:
  systems_dir: {type: string, description: folder of the per-system YAML files}
  examples_dir:
    type: [string, "null"]
    description: folder of the example systems beyond the paper (snakemake examples; not in the default target)
  results_dir: {type: string, description: where the pipeline writes its artifacts}
  embedding:
    type: object
    additionalProperties: false
    required: [verify_samples, verify_tolerance, range_grid, quadrature_nodes, seed]
    properties:
      verify_samples: {type: integer, minimum: 10}
      verify_tolerance: {type: number, exclusiveMinimum: 0}
      range_grid: {type: integer, minimum: 3}
      quadrature_nodes: {type: integer, minimum: 1, maximum: 200}
      seed: {type: integer, minimum: 0}
  synthesis:
    type: object
    additionalProperties: false
    required: [solver, solver_options, lmi_margin, check_tolerance, reconstruction_tolerance, max_refinements,
               improvement_tolerance, patience, backoff, backoff_margin, coupling_ratio,
               conditioning_iterations, recovery]
    properties:
      solver: {type: string, enum: [CLARABEL, SCS, CVXOPT, MOSEK]}
      solver_options: {type: object}
      lmi_margin: {type: number, minimum: 0}
      check_tolerance: {type: number, exclusiveMinimum: 0}
      reconstruction_tolerance: {type: number, exclusiveMinimum: 0}
      max_refinements: {type: integer, minimum: 0, maximum: 50}
      improvement_tolerance: {type: number, minimum: 0}
      patience: {type: integer, minimum: 1}
      backoff: {type: number, minimum: 0, maximum: 1}
      backoff_margin: {type: number, exclusiveMinimum: 0}
      coupling_ratio: {type: number, minimum: 1}
      conditioning_iterations: {type: integer, minimum: 1, maximum: 20}
      recovery:
        description: >
          what the controller step tries when it fails at (backoff, coupling_ratio): the same X, Y with
          bounded controller variables, then these back-offs, each with these coupling ratios
        type: object
        additionalProperties: false
        required: [backoffs, coupling_ratios, solver_retries]
        properties:
          backoffs: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 1}}
          coupling_ratios: {type: array, minItems: 1, items: {type: number, minimum: 1}}
          solver_retries: {type: array, items: {type: object}}
  analysis:
    type: object
    additionalProperties: false
    required: [frozen_grid, lti_grid, certificate_tolerance, sampled_points, seed]
    properties:
      frozen_grid: {type: integer, minimum: 2}
      lti_grid: {type: integer, minimum: 2}
      sampled_points:
        type: integer
        minimum: 1
        description: with more than two scheduling variables, random points of P (besides its vertices) per grid
      seed: {type: integer}
      certificate_tolerance: {type: number, exclusiveMinimum: 0}
  simulation:
    type: object
    additionalProperties: false
    required: [method, rtol, atol, output_rate, divergence_bound]
    properties:
      method: {type: string, enum: [CVODE, BDF, Radau, LSODA, RK45, DOP853]}
      rtol: {type: number, exclusiveMinimum: 0}
      atol: {type: number, exclusiveMinimum: 0}
      output_rate: {type: number, exclusiveMinimum: 0}
      divergence_bound:
        type: number
        exclusiveMinimum: 1
        description: a run stops as left_region when a plant state leaves the state region scaled by this about its centre
  velocity:
    type: object
    additionalProperties: false
    required: [anti_windup_gain, rate_terms, dc_condition_tolerance]
    properties:
      anti_windup_gain: {type: number, minimum: 0, description: back-calculation gain of the velocity controller, 1/s}
      rate_terms: {type: boolean, description: keep the -dBk/dt e and -dDk/dt e terms}
      dc_condition_tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
  metrics:
    type: object
    additionalProperties: false
    required: [settling_band, oscillation_window]
    properties:
      settling_band: {type: number, exclusiveMinimum: 0, maximum: 1}
      oscillation_window: {type: number, exclusiveMinimum: 0, maximum: 1}
  figures:
    type: object
    additionalProperties: false
    required: [size, dpi, font_size]
    properties:
      size: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 2, maxItems: 2}
      dpi: {type: integer, minimum: 50, maximum: 1200}
      font_size: {type: number, minimum: 4, maximum: 30}
  incremental_gain:
    description: the empirical incremental-gain measurement (snakemake target incremental_gain)
    type: object
    additionalProperties: false
    required: [systems, pairs, seed, search_evaluations, search_amplitude, operating_grid, method, rtol, atol]
    properties:
      systems: {type: array, items: {type: string}, minItems: 1,
                description: the systems measured (each needs an incremental_gain section)}
      pairs: {type: integer, minimum: 1, description: random pairs per system and controller kind}
      seed: {type: integer, minimum: 0}
      search_evaluations: {type: integer, minimum: 0, description: pair evaluations of each of the two searches}
      search_amplitude: {type: number, exclusiveMinimum: 0, maximum: 1,
                         description: size of the local search's start change of w, relative to the ranges}
      operating_grid:
        description: rest points (r, d_i) at which the loop is linearized, points per axis
        type: array
        items: {type: integer, minimum: 1}
        minItems: 2
        maxItems: 2
      method: {type: string, enum: [CVODE, LSODA, BDF, Radau]}
      rtol: {type: number, exclusiveMinimum: 0}
      atol: {type: number, exclusiveMinimum: 0}
  sweep:
    description: the disturbance/reference sweep (snakemake target sweep)
    type: object
    additionalProperties: false
    required: [systems, scenario, disturbance_factors, reference_factors, points_per_job]
    properties:
      systems: {type: array, items: {type: string}, minItems: 1}
      scenario: {type: string, description: the scenario whose disturbance and reference are scaled}
      disturbance_factors: {$ref: "#/$defs/range"}
      reference_factors: {$ref: "#/$defs/range"}
      points_per_job: {type: integer, minimum: 1, description: sweep points simulated by one job}
$defs:
  range:
    description: "factors start + k (stop - start) / (count - 1), k = 0 .. count - 1, times the scenario's value"
    type: object
    additionalProperties: false
    required: [start, stop, count]
    properties:
      start: {type: number}
      stop: {type: number}
      count: {type: integer, minimum: 1}
