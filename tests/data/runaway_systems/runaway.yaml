# A loop built to diverge (tests/test_divergence.py): an open-loop unstable plant with a
# hardening cubic (finite escape time), q'' = q + q^3 - d q' + F. Undisturbed it is
# stabilised and tracks; in the scenario `runaway` the plant input saturates at 0.05 while
# holding q = 1 needs F = -2: no controller can, and the run leaves the state region.
name: runaway
title: Unstable cubic oscillator (a loop that diverges)
parameters: {d: 0.5}
states:
  q: {unit: m}
  v: {unit: m/s}
inputs: [{name: F, unit: N}]
outputs: [{name: q, expression: q, unit: m}]
dynamics:
  q: v
  v: q + q**3 - d*v + F
state_region: {q: [-1.5, 1.5], v: [-10, 10]}
embedding:
  incremental: {scheduling: {p: q**2}, range: {p: [0, 2.25]}}
  standard: {scheduling: {p: q**2}, range: {p: [0, 2.25]}}
weights: {W1: 0.5*(s + 3)/(s + 2*pi), W2: 10*(s + 50)/(s + 5e4), W3: 1.0, M: (s + 2*pi)/s}
observer: {decay_rate: 10}
targets: {gamma: {}}
scenarios:
  undisturbed: {horizon: 10, reference: [[0, 0.0], [1, 0.5]], disturbance: 0.0}
  runaway: {horizon: 10, reference: [[0, 0.0], [1, 1.0]], disturbance: 0.0, saturation: 0.05}
incremental_gain: {horizon: 5, reference: [-0.5, 0.5], disturbance: [-1, 1], bandwidth: 10}
