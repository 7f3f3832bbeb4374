# SMC+SMC gains for flight on ESTIMATED state (docs/tuning.md, "Tuning on estimated
# state"): the Section 5.2 helix flown through the simulated IMU/UWB sensors and the
# tightly coupled EKF, three sensor seeds, nominal and Case 1, validated on unseen seeds,
# the paper's estimator chain and a payload case. Gains tuned on perfect state (the
# default config) can be too stiff for a noisy estimate: the Table-4-fit outer boundary
# layer (phi = 0.1 m/s, eta/phi = 48 1/s) turns the estimate's velocity noise into
# attitude-command jumps that drive the gyro past its +-1000 deg/s (docs/estimation.md).
#   quadsmc tune --config data/tuning/estimated_state.yaml --out out/tune_est
schema: quadsmc.tuning/1
name: estimated_state
start_gains: paper_smc
vehicle: paper_table1
rates: {outer_hz: 100, inner_hz: 1000}
parameters:
  - {gain: outer.c, axes: xy, lower: 0.2, upper: 10}
  - {gain: outer.c, axes: z, lower: 0.2, upper: 10}
  - {gain: outer.k, axes: xy, lower: 0.2, upper: 10}
  - {gain: outer.k, axes: z, lower: 0.2, upper: 10}
  - {gain: outer.eta, axes: xy, lower: 0.2, upper: 30}
  - {gain: outer.eta, axes: z, lower: 0.2, upper: 30}
  - {gain: outer.phi, axes: xy, lower: 0.02, upper: 5}
  - {gain: outer.phi, axes: z, lower: 0.02, upper: 5}
  - {gain: inner.beta, axes: all, lower: 1, upper: 50}
  - {gain: inner.lambda, axes: all, lower: 0.5, upper: 50}
training:
  trajectories:
    - {scenario: experiment_helix_ranges, seeds: [1, 2, 3]}
  cases:
    - {name: nominal}
    - name: case1
      disturbances:
        - {type: mass_step, t_s: 8, delta_kg: 0.5}
        - {type: inertia_step, t_s: 16, delta_fraction: 0.1}
validation:
  # Verdict limits export checks (written into gains.yaml). 0.2 m late position RMS: Table 7's
  # +-0.2 m band. The paper's chain alone lags ~0.13 m at 1 m/s range rate (its range KF has a
  # steady gain of 0.072, docs/estimation.md), so export's perfect-state default of 0.1 m would
  # fail the estimator, not the gains.
  limits: {max_position_rms_last_half_m: 0.2}
  trajectories:
    # Sensor seeds the search never saw, on both estimator chains.
    - {scenario: experiment_helix_ranges, seeds: [100, 101, 102, 103]}
    - {scenario: experiment_helix_smc, name: experiment_helix_position, seeds: [100, 101]}
  cases:
    - {name: nominal}
    - name: payload
      disturbances:
        - {type: mass_step, t_s: 6, delta_kg: 0.4}
        - {type: force_W, shape: sin, amplitude_N: [0.2, 0.2, 0.1], omega_radps: 0.5, t_start_s: 10}
cost:
  tracking: iae
  aggregate: mean
  divergence_penalty: 100
  weights: {position: 1.0, attitude: 0.2, effort: 0.05, chattering: 0.05, saturation: 1.0, settling: 0.1, late: 1.0}
constraints:
  mode: auto
  penalty_weight: 10
  max_tilt_deg: 35
  max_thrust_ratio: 2.5
  max_moment_Nm: 2500
  max_saturation_share: 0.05
search:
  seed: 1
  threads: 0
  # One evaluation flies 6 estimated-state runs (~0.4 s on one core): ~250 evaluations.
  max_time_s: 150
  stages:
    - {algorithm: GN_ISRES, max_evaluations: 150, population: 20, max_time_s: 100}
    - {algorithm: LN_COBYLA, max_evaluations: 100, initial_step: 0.05, xtol_rel: 1e-4}
report: {sensitivity: false}
