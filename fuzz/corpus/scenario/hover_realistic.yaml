# A 1 m step in x and z on a realistic vehicle with motor limits (thrust-to-weight 2),
# under a seeded random gust. Not from the paper: a check of saturation handling.
name: hover_realistic
vehicle: quad_2kg_realistic
controller: smc
gains: paper_smc
duration_s: 10
trajectory: {type: step, from_m: [0, 0, 1], to_m: [1, 0, 2], t_step_s: 1.0}
initial_state: {position_m: [0, 0, 1]}
disturbances:
  - {type: gust_W, sigma_N: [0.5, 0.5, 0.2], correlation_time_s: 0.5, seed: 7}
