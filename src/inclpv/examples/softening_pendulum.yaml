# Beyond the paper: a single-input plant with TWO scheduling variables in each embedding.
# A mass on a hardening spring that also hangs as a pendulum (restoring force k1 q + k2 q^3
# + k3 sin q): the Jacobian -k1 - 3 k2 q^2 - k3 cos q is affine in (q^2, cos q), the primal
# form -k1 - k2 q^2 - k3 sinc q in (q^2, sinc q).
name: softening_pendulum
title: Pendulum on a hardening spring (two scheduling variables)
parameters:
  k1: 0.5
  k2: 2.0
  k3: 4.0
  d: 0.4
states:
  q: {unit: rad, description: angle}
  v: {unit: rad/s, description: angular velocity}
inputs:
  - {name: T, unit: N m, description: torque}
outputs:
  - {name: q, expression: q, unit: rad}
dynamics:
  q: v
  v: -k1*q - k2*q**3 - k3*sin(q) - d*v + T
state_region:
  q: [-1.5, 1.5]
  v: [-10, 10]
embedding:
  incremental:
    scheduling: {p1: q**2, p2: cos(q)}
    range: {p1: [0, 2.25], p2: [0.07, 1]}     # cos(1.5) = 0.0707
  standard:
    scheduling: {p1: q**2, p2: sinc(q)}
    range: {p1: [0, 2.25], p2: [0.66, 1]}     # sinc(1.5) = 0.665
weights:
  W1: 0.5*(s + 3)/(s + 2*pi)
  W2: 10*(s + 50)/(s + 5e4)
  W3: 1.5
  M: (s + 2*pi)/s
observer: {decay_rate: 10}
targets:
  gamma: {}
scenarios:
  undisturbed:
    horizon: 20
    reference: [[0, 0.0], [2, 0.6], [10, -0.8]]
    disturbance: 0.0
  disturbed:
    horizon: 20
    reference: [[0, 0.0], [2, 0.6], [10, -0.8]]
    disturbance: -4                     # W3*d_i = -6 N m at the plant input
# The controllers on a computer (the sampled runs of `snakemake --cores 2 examples`): an assumed
# sampling time, zero-order hold, exact measurements.
sampling:
  time: 0.005
  method: exact
