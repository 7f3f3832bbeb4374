# Every kind of varied input, on two base scenarios (for the determinism tests).
schema: quadsmc.sweep/1
seed: 11
samples: 12
scenarios: [hover_pd.yaml, circle]
gains: paper_pd
vary:
  mass: {normal: [0, 0.1], unit: abs}
  inertia: {uniform: [-10, 10]}
  drag: {uniform: [0, 0.05], unit: abs}
  payload: {t_s: {uniform: [2, 6]}, mass: {uniform: [0, 10], unit: pct}}
  force_W: {x: {normal: [0, 0.3]}, z: {uniform: [-0.5, 0.5]}}
  torque_B: {y: {normal: [0, 0.05]}}
  gust_W: {sigma_N: {uniform: [0, 0.5]}, correlation_time_s: 0.3}
  initial_position_m: {x: {uniform: [-0.1, 0.1]}}
limits: {max_position_rms_last_half_m: 0.05}
