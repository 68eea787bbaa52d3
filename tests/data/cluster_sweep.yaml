# The sweep of the SLURM integration test (make test-cluster): Duffing only, 4 points in
# 2 jobs per controller kind (standard, incremental, velocity).
sweep:
  systems: [duffing]
  scenario: disturbed
  disturbance_factors: {start: 0.0, stop: 1.5, count: 4}
  reference_factors: {start: 1.0, stop: 1.0, count: 1}
  points_per_job: 2
