# Overlay (--configfile) for tests/test_divergence.py: the pipeline on the one system of
# tests/data/runaway_systems, which has a scenario built to diverge.
systems_dir: tests/data/runaway_systems
examples_dir: null   # no examples
incremental_gain: {systems: [runaway]}
sweep: {systems: [runaway], scenario: runaway}
