# Beyond the paper: two inputs and two measured outputs. Two masses on linear springs to the
# wall, each driven by its own force, coupled by a hardening cubic spring kc (q1 - q2)^3;
# both positions measured. One scheduling variable p = (q1 - q2)^2 in each embedding.
name: two_masses
title: Two masses coupled by a cubic spring (two inputs, two outputs)
parameters:
  m1: 1.0
  m2: 2.0
  k: 1.0
  kc: 3.0
  d: 0.5
states:
  q1: {unit: m, description: position of mass 1}
  v1: {unit: m/s, description: velocity of mass 1}
  q2: {unit: m, description: position of mass 2}
  v2: {unit: m/s, description: velocity of mass 2}
inputs:
  - {name: F1, unit: N, description: force on mass 1}
  - {name: F2, unit: N, description: force on mass 2}
outputs:
  - {name: q1, expression: q1, unit: m}
  - {name: q2, expression: q2, unit: m}
dynamics:
  q1: v1
  v1: (-k*q1 - kc*(q1 - q2)**3 - d*v1 + F1)/m1
  q2: v2
  v2: (-k*q2 + kc*(q1 - q2)**3 - d*v2 + F2)/m2
state_region:
  q1: [-1, 1]
  v1: [-10, 10]
  q2: [-1, 1]
  v2: [-10, 10]
embedding:
  incremental:
    scheduling: {p: (q1 - q2)**2}
    range: {p: [0, 4]}
  standard:
    scheduling: {p: (q1 - q2)**2}
    range: {p: [0, 4]}
weights:                       # one entry per channel (W1, M: per output; W2, W3: per input)
  W1: [0.5*(s + 3)/(s + 2*pi), 0.5*(s + 3)/(s + 2*pi)]
  W2: 10*(s + 50)/(s + 5e4)    # one value: the same filter on both inputs
  W3: [1.0, 1.0]
  M: (s + 2*pi)/s
observer: {decay_rate: 10}
# The controllers on a computer (the sampled runs of `snakemake --cores 2 examples`): an assumed
# sampling time, zero-order hold, exact measurements.
sampling:
  time: 0.002
  method: exact
# Empirical incremental gain (inclpv.studies.incremental_gain): pairs of runs of 10 s from rest at
# r* = 0 on both outputs, each reference channel drawn in [-0.5, 0.5] m, each disturbance
# channel in [-2, 2] N, noise up to 10 rad/s.
incremental_gain:
  horizon: 10
  operating_point: 0
  reference: [-0.5, 0.5]
  disturbance: [-2, 2]
  bandwidth: 10
targets:
  gamma: {}
scenarios:
  undisturbed:
    horizon: 20
    reference: [[0, [0.0, 0.0]], [2, [0.5, -0.3]], [10, [-0.4, 0.4]]]   # levels of (q1, q2)
    disturbance: [0.0, 0.0]
  disturbed:
    horizon: 20
    reference: [[0, [0.0, 0.0]], [2, [0.5, -0.3]], [10, [-0.4, 0.4]]]
    disturbance: [-3.0, 2.0]
