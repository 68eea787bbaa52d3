# Beyond the paper: THREE scheduling variables. A single-input oscillator whose restoring
# force k1 q + k2 q^3 + k4 q^5 + k3 sin q has the Jacobian -k1 - 3 k2 q^2 - 5 k4 q^4 - k3 cos q,
# affine in (q^2, q^4, cos q); the primal form in (q^2, q^4, sinc q). The box P over the three
# correlated variables is conservative: a test of n_p = 3 (8 vertices, sampled frozen grids).
name: three_scheduling
title: Oscillator with three scheduling variables
parameters:
  k1: 0.5
  k2: 1.0
  k3: 2.0
  k4: 0.5
  d: 0.5
states:
  q: {unit: m, description: position}
  v: {unit: m/s, description: velocity}
inputs:
  - {name: F, unit: N, description: force}
outputs:
  - {name: q, expression: q, unit: m}
dynamics:
  q: v
  v: -k1*q - k2*q**3 - k4*q**5 - k3*sin(q) - d*v + F
state_region:
  q: [-1.2, 1.2]
  v: [-10, 10]
embedding:
  incremental:
    scheduling: {p1: q**2, p2: q**4, p3: cos(q)}
    range: {p1: [0, 1.44], p2: [0, 2.0736], p3: [0.36, 1]}    # cos(1.2) = 0.362
  standard:
    scheduling: {p1: q**2, p2: q**4, p3: sinc(q)}
    range: {p1: [0, 1.44], p2: [0, 2.0736], p3: [0.77, 1]}    # sinc(1.2) = 0.777
weights:
  W1: 0.5*(s + 3)/(s + 2*pi)
  W2: 10*(s + 50)/(s + 5e4)
  W3: 1.0
  M: (s + 2*pi)/s
observer: {decay_rate: 10}
targets:
  gamma: {}
scenarios:
  undisturbed:
    horizon: 20
    reference: [[0, 0.0], [2, 0.5], [10, -0.7]]
    disturbance: 0.0
  disturbed:
    horizon: 20
    reference: [[0, 0.0], [2, 0.5], [10, -0.7]]
    disturbance: -5
# The controllers on a computer (the sampled runs of `snakemake --cores 2 examples`): an assumed
# sampling time, zero-order hold, exact measurements.
sampling:
  time: 0.005
  method: exact
