# Beyond the paper: a plant whose scheduling maps are derived, not written (embedding: auto),
# with four scheduling variables in each form. A pendulum on a spring hardening to fifth order,
# with smooth Coulomb friction Fc tanh(v/v0): df/dx is affine in q^2, q^4, cos(q) and
# tanh(v/v0)^2, the primal form in q^2, q^4, sinc(q) and tanh(v/v0)/(v/v0); inclpv finds both
# and their ranges (`inclpv embedding --system friction_oscillator --explain`).
name: friction_oscillator
title: Pendulum on a hardening spring with Coulomb friction (derived scheduling)
parameters:
  m: 1.0      # kg m^2, inertia
  k1: 1.0     # N m/rad
  k2: 2.0     # N m/rad^3
  k3: 1.0     # N m/rad^5
  k4: 2.0     # N m, pendulum (m g l)
  Fc: 0.5     # N m, Coulomb friction level
  v0: 0.5     # rad/s, velocity scale of the friction smoothing
  d: 0.1      # N m s/rad, viscous damping
states:
  q: {unit: rad, description: angle}
  v: {unit: rad/s, description: angular velocity}
inputs:
  - {name: F, unit: N m, description: torque}
outputs:
  - {name: q, expression: q, unit: rad}
dynamics:
  q: v
  v: (-k1*q - k2*q**3 - k3*q**5 - k4*sin(q) - Fc*tanh(v/v0) - d*v + F)/m
state_region:
  q: [-1, 1]
  v: [-4, 4]
embedding:
  incremental: auto
  standard: auto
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
    reference: [[0, 0.0], [2, 0.5], [10, -0.5]]
    disturbance: 0.0
  disturbed:
    horizon: 20
    reference: [[0, 0.0], [2, 0.5], [10, -0.5]]
    disturbance: -2                     # W3*d_i = -3 N m at the plant input
# The controllers on a computer (the sampled runs of `snakemake --cores 2 examples`): an assumed
# sampling time, zero-order hold, exact measurements.
sampling:
  time: 0.005
  method: exact
