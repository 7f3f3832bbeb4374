# Tuning the SMC+SMC gains for the user's vehicle and site (README.md, "Your own
# vehicle"), with the calibration and identified vehicle given on the command line:
#   quadsmc tune --config tune.yaml --calibration calibration.yaml --vehicle my_quad_identified.yaml --out tune
# Training: the site flight on estimated state, three sensor seeds, nominal and a
# payload step; held out: seeds the search never saw and a push.
schema: quadsmc.tuning/1
name: my_quad
start_gains: experiment_smc   # the paper's gains limit-cycle with a 30 ms motor lag (e_R RMS ~0.4 rad)
rates: {outer_hz: 100, inner_hz: 1000}
parameters:
  - {gain: outer.c, axes: xy, lower: 0.2, upper: 10}
  - {gain: outer.k, axes: xy, lower: 0.2, upper: 10}
  - {gain: outer.eta, axes: xy, lower: 0.2, upper: 30}
  - {gain: outer.phi, axes: xy, lower: 0.02, upper: 5}
  - {gain: inner.beta, axes: all, lower: 1, upper: 50}
  - {gain: inner.lambda, axes: all, lower: 0.5, upper: 50}
training:
  trajectories:
    - {scenario: my_site_flight.yaml, seeds: [1, 2, 3]}
  cases:
    - {name: nominal}
    - name: payload
      disturbances: [{type: mass_step, t_s: 6, delta_kg: 0.2}]
validation:
  limits: {max_position_rms_last_half_m: 0.2}
  trajectories:
    - {scenario: my_site_flight.yaml, seeds: [100, 101]}
  cases:
    - {name: nominal}
    - name: push
      disturbances: [{type: force_W, shape: sin, amplitude_N: [0.2, 0.2, 0.1], omega_radps: 0.5, t_start_s: 5}]
constraints: {max_tilt_deg: 35}
search:
  seed: 1
  stages:
    - {algorithm: LN_COBYLA, max_evaluations: 120, initial_step: 0.05, xtol_rel: 1e-4}
report: {sensitivity: false}
