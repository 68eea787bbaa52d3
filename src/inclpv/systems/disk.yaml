# Unbalanced disk, paper Section V-B, eq. (disc), Table I; weights: docs/explanation/generalized-plant.md.
name: disk
title: Unbalanced disk
parameters:       # Table I of the paper
  g: 9.8          # m/s^2
  J: 2.4e-4       # kg m^2
  Km: 11          # rad/(V s^2) * s (motor gain)
  l: 0.041        # m
  M: 0.076        # kg
  tau: 0.40       # s
states:
  theta: {unit: rad, description: angle}
  omega: {unit: rad/s, description: angular velocity}
inputs:
  - {name: V, unit: V, description: motor voltage}
outputs:
  - {name: theta, expression: theta, unit: rad}
dynamics:
  theta: omega
  omega: M*g*l/J*sin(theta) - omega/tau + Km/tau*V
state_region:
  theta: [-2*pi, 2*pi]
  omega: [-50, 50]
embedding:
  incremental:      # eq. (discincrLPV): psi = cos(theta)
    scheduling: {p: cos(theta)}
    range: {p: [-1, 1]}
  standard:         # eq. (discLPV): psi_s = sinc(theta) = sin(theta)/theta, sinc(0) = 1
    scheduling: {p: sinc(theta)}
    range: {p: [-0.22, 1]}
weights:
  W1: 0.5012*(s + 4)/(s + pi)
  W2: (s + 40)/(s + 4000)
  W3: 0.5
  M: (s + pi)/s
# disturbance observer (Theorem 9): decay rate of the estimation error, 1/s (docs/explanation/observer.md)
observer: {decay_rate: 100}
targets:
  gamma: {standard: 1.1, incremental: 1.2}
scenarios:
  # both scenarios use the same reference, which starts at t = 10 s as in the paper's
  # disturbed experiment (time to compensate d_i), so the runs compare sample by sample
  undisturbed:
    horizon: 50
    reference: [[0, 0.0], [10, pi/2], [20, 0.0], [30, -pi/2], [40, 0.0]]
    disturbance: 0.0
    saturation: 10                       # |V| <= 10 V at the plant input
  disturbed:
    horizon: 50
    reference: [[0, 0.0], [10, pi/2], [20, 0.0], [30, -pi/2], [40, 0.0]]
    disturbance: 100                     # W3*d_i = 50 V, added before saturation
    saturation: 10
# The experiment twin (inclpv.control.sampled): the paper's controllers ran at 5 ms, the lowest sampling
# time of the setup, with the input saturated at 10 V (both given by the paper). The rest are
# assumptions: zero-order-hold discretization, no computation delay, theta from an encoder of
# 2000 counts per revolution, omega (estimated on the setup) with 0.01 rad/s of white noise.
# The logs hold the plant between the samples too (intersample), the controller's signals held.
sampling:
  time: 0.005
  method: exact
  delay: 0
  resolution: {theta: 2*pi/2000}
  noise: {omega: 0.01}
  seed: 0
  intersample: 4   # the plant logged every millisecond between the samples
# A design that fits the 5 ms sampling (inclpv.PoleRegion; `snakemake --cores 2 pole_regions
# sampled_design`): no closed-loop pole faster than half the Nyquist frequency, pi/(2 Ts) = 314
# rad/s. W2's pole at 4000 rad/s is a closed-loop pole of every controller (W2's state is not
# measured), so this design's W2 is the paper's below 300 rad/s: its pole moved to 300 rad/s,
# its gain scaled by 300/4000 so that it is unchanged below. The observer, integrated over each
# sample with the measurement held, decays at 30/s instead of 100/s (alpha Ts = 0.15, not 0.5).
sampled_design:
  pole_region: {nyquist_fraction: 0.5}
  weights:
    W2: 300/4000*(s + 40)/(s + 300)
  observer: {decay_rate: 30}
# Empirical incremental gain (inclpv.studies.incremental_gain): no input saturation in the
# generalized plant; r in [-2, 2] rad, d_i in [-20, 20] (W3 d_i up to 10 V).
incremental_gain:
  horizon: 10
  operating_point: 0
  reference: [-2, 2]
  disturbance: [-20, 20]
  bandwidth: 20
