# examples/own_vehicle/tune.yaml at test size (walkthrough_test.sh): the same site
# flight on estimated state, shortened, one seed each, a few evaluations. What the
# test checks is the chain (calibration and identified vehicle in, provenance out),
# not the gains' quality.
schema: quadsmc.tuning/1
name: my_quad_small
start_gains: experiment_smc   # the paper's gains limit-cycle with a 30 ms motor lag (e_R RMS ~0.4 rad)
rates: {outer_hz: 100, inner_hz: 1000}
parameters:
  - {gain: inner.beta, axes: all, lower: 1, upper: 50}
  - {gain: inner.lambda, axes: all, lower: 0.5, upper: 50}
training:
  trajectories:
    - {scenario: ../../../examples/own_vehicle/my_site_flight.yaml, duration_s: 4, seeds: [1]}
validation:
  trajectories:
    - {scenario: ../../../examples/own_vehicle/my_site_flight.yaml, duration_s: 4, seeds: [100]}
  cases: [{name: nominal}]
search:
  seed: 1
  restarts: 0
  convergence_rounds: 1
  stages: [{algorithm: LN_COBYLA, max_evaluations: 6, initial_step: 0.05}]
report: {sensitivity: false, plots: false}
