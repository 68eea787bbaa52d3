# A small sweep and incremental-gain measurement for the tests (overlaid on config/config.yaml
# with --configfile): the same code paths, a fraction of the points.
incremental_gain:
  systems: [duffing, disk]
  pairs: 5
  seed: 20212
  search_evaluations: 4
  search_amplitude: 0.05
  operating_grid: [3, 2]
  method: CVODE
  rtol: 1.0e-8
  atol: 1.0e-10
sweep:
  systems: [duffing, disk]
  scenario: disturbed
  disturbance_factors: {start: 0.0, stop: 2.0, count: 3}
  reference_factors: {start: 1.0, stop: 1.0, count: 1}
  points_per_job: 2
