# Example of Scorletti et al. (2015), paper Section V-C, eq. (scorsys).
# phi's linear branches use 49/18 instead of the printed 2.72: 49/18 makes phi continuous
# at |x1| = 5/3 (with 2.72 it jumps by about 2e-3), docs/explanation/embedding.md.
name: scorletti
title: Scorletti et al. example
parameters:
  c: 49/18
states:
  x1: {unit: "-", description: first state (output)}
  x2: {unit: "-", description: second state}
inputs:
  - {name: u, unit: "-", description: input}
outputs:
  - {name: x1, expression: x1, unit: "-"}
dynamics:
  x1: -100*Piecewise((0.9*x1**3 - 2*Abs(x1)*x1 + 1.2*x1, Abs(x1) < 5/3), (2*x1 - c, x1 > 0), (2*x1 + c, True)) - 70*x2 + 300*u
  x2: 70*x1 - 14*x2
state_region:
  x1: [-4, 4]
  x2: [-20, 20]
# phi_delta reaches 2.033 just inside |x1| = 5/3, above the paper's P = [-0.3, 2]; the
# paper's range is kept (its gamma is the target) and the excess is reported, not hidden.
allow_range_excess: true
embedding:
  incremental:      # eq. (scordifsys): psi = phi_delta(x1) = dphi/dx1
    scheduling: {p: "Piecewise((2.7*x1**2 - 4*Abs(x1) + 1.2, Abs(x1) < 5/3), (2, True))"}
    range: {p: [-0.3, 2]}
  standard:         # not in the paper: psi_s = phi(x1)/x1, continuous at x1 = 0 (value 1.2)
    scheduling: {p: "Piecewise((0.9*x1**2 - 2*Abs(x1) + 1.2, Abs(x1) < 5/3), (2 - c/Abs(x1), True))"}
    range: {p: [4/45, 2]}   # min of phi(x1)/x1 is 4/45 at |x1| = 10/9
weights:
  W1: 50/(s + 2*pi)
  W2: 10*(s + 10)/(s + 1000)
  W3: 0.1
  M: (s + 2*pi)/s
# disturbance observer (Theorem 9): decay rate of the estimation error, 1/s (docs/explanation/observer.md)
observer: {decay_rate: 300}
targets:
  gamma: {incremental: 1.0}
scenarios:
  undisturbed:
    horizon: 14
    # a staircase through the cubic (|x1| < 5/3) and the linear (|x1| >= 5/3) parts of phi
    reference: [[0, 0.0], [1, 1.0], [3, 2.5], [5, 1.0], [7, -1.0], [9, -2.5], [11, 0.0]]
    disturbance: 0.0
    prefilter: 1000/(s + 1000)
  disturbed:
    horizon: 14
    reference: [[0, 0.0], [1, 1.0], [3, 2.5], [5, 1.0], [7, -1.0], [9, -2.5], [11, 0.0]]
    disturbance: 5                       # W3*d_i = 0.5 at the plant input
    prefilter: 1000/(s + 1000)
# A design that fits a 5 ms sampling, the disk's (inclpv.PoleRegion; `snakemake --cores 2
# pole_regions sampled_design`, the twin with exact measurements): no closed-loop pole faster
# than half its Nyquist frequency, 314 rad/s. W2's pole at 1000 rad/s is a closed-loop pole
# of every controller, so this design's W2 is the paper's below 280 rad/s: its pole moved to
# 280 rad/s, its gain scaled to stay unchanged below.
sampled_design:
  sampling_time: 0.005
  pole_region: {nyquist_fraction: 0.5}
  weights:
    W2: 10*280/1000*(s + 10)/(s + 280)
# Empirical incremental gain (inclpv.studies.incremental_gain): a faster loop, shorter runs; r kept
# in |x1| <= 1.5, below the band 1.66 < |x1| < 5/3 where psi leaves P = [-0.3, 2].
incremental_gain:
  horizon: 3
  operating_point: 0
  reference: [-1.5, 1.5]
  disturbance: [-2, 2]
  bandwidth: 200
