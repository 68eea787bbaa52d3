# Duffing oscillator, paper Section V-A, eq. (duffNL); weights: docs/explanation/generalized-plant.md.
name: duffing
title: Duffing oscillator
parameters:
  m: 1.0      # kg
  k1: 0.5     # N/m
  k2: 5.0     # N/m^3
  d: 0.2      # N s/m
states:
  q: {unit: m, description: position}
  v: {unit: m/s, description: velocity}
inputs:
  - {name: F, unit: N, description: force}
outputs:
  - {name: q, expression: q, unit: m}
dynamics:
  q: v
  v: (-k1*q - k2*q**3 - d*v + F)/m
# The compact region X_p on which the embeddings must hold: |q| <= sqrt(2) keeps q^2 in P.
state_region:
  q: [-sqrt(2), sqrt(2)]
  v: [-10, 10]
embedding:
  incremental:      # differential embedding: df/dx = A(psi(x)), eq. (duffincr)
    scheduling: {p: q**2}
    range: {p: [0, 2]}
  standard:         # primal embedding: f(x) = A_s(psi_s(x)) x, eq. (duffLPV)
    scheduling: {p: q**2}
    range: {p: [0, 2]}
weights:
  W1: 0.501*(s + 3)/(s + 2*pi)
  W2: 10*(s + 50)/(s + 5e4)
  W3: 1.5
  M: (s + 2*pi)/s
# disturbance observer (Theorem 9): decay rate of the estimation error, 1/s (docs/explanation/observer.md)
observer: {decay_rate: 10}
targets:
  gamma: {standard: 0.94, incremental: 1.2}
scenarios:
  undisturbed:
    horizon: 30
    reference: [[0, 0.0], [5, 0.5]]     # (time s, value m), piecewise constant
    disturbance: 0.0
  disturbed:
    horizon: 30
    reference: [[0, 0.0], [5, 0.5]]
    disturbance: -32/3                   # d_i; W3*d_i = -16 N at the plant input
# A design that fits a 5 ms sampling, the disk's (inclpv.PoleRegion; `snakemake --cores 2
# pole_regions sampled_design`, the twin with exact measurements): no closed-loop pole faster
# than half its Nyquist frequency, 314 rad/s. W2's pole at 5·10⁴ rad/s is a closed-loop pole
# of every controller, so this design's W2 is the paper's below 280 rad/s: its pole moved to
# 280 rad/s, its gain scaled to stay unchanged below.
sampled_design:
  sampling_time: 0.005
  pole_region: {nyquist_fraction: 0.5}
  weights:
    W2: 10*280/5e4*(s + 50)/(s + 280)
# Empirical incremental gain (inclpv.studies.incremental_gain): pairs of runs of 10 s from rest at
# r* = 0, r drawn in [-0.8, 0.8] m, d_i in [-8, 8] (W3 d_i up to 12 N), noise up to 20 rad/s.
incremental_gain:
  horizon: 10
  operating_point: 0
  reference: [-0.8, 0.8]
  disturbance: [-8, 8]
  bandwidth: 20
