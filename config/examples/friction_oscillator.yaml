# Beyond the paper: a plant whose scheduling maps are derived, not written (embedding: auto).
# A mass on a hardening spring with smooth Coulomb friction Fc tanh(v/v0): df/dx holds q^2 and
# 1/cosh(v/v0)^2, the primal form q^2 and tanh(v/v0)/(v/v0); inclpv finds both and their ranges.
name: friction_oscillator
title: Hardening oscillator with smooth Coulomb friction (derived scheduling)
parameters:
  m: 1.0      # kg
  k1: 1.0     # N/m
  k2: 4.0     # N/m^3
  Fc: 0.5     # N, Coulomb friction level
  v0: 0.5     # m/s, velocity scale of the friction's smoothing
  d: 0.1      # N s/m, viscous damping
states:
  q: {unit: m, description: position}
  v: {unit: m/s, description: velocity}
inputs:
  - {name: F, unit: N, description: force}
outputs:
  - {name: q, expression: q, unit: m}
dynamics:
  q: v
  v: (-k1*q - k2*q**3 - Fc*tanh(v/v0) - d*v + F)/m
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
    disturbance: -2                     # W3*d_i = -3 N at the plant input
