$schema: "https://json-schema.org/draft/2020-12/schema"
title: inclpv global configuration (config/config.yaml)
type: object
additionalProperties: false
required: [systems_dir, results_dir, embedding]
properties:
  systems_dir: {type: string, description: folder of the per-system YAML files}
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
