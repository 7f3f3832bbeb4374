# The built-in sweep (`quadsmc sweep --out DIR` without --config): the gains
# (--gains, else the paper's SMC+SMC) on the helix, circle and rectangle over
# +-20 % mass and inertia, up to +100 % drag, a payload step and random gusts.
# Sample i flies scenario i mod 3.
schema: quadsmc.sweep/1
seed: 1
samples: 300
scenarios: [helix, circle, rectangle]
gains: paper_smc
vary:
  mass: {uniform: [-20, 20], unit: pct}           # true mass from t = 0; the controller keeps 2 kg
  inertia: {uniform: [-20, 20]}                   # percent of the nominal J
  drag: {uniform: [0, 100], unit: pct}            # the controller's model follows (drag is part of it)
  payload:                                        # a mass picked up in flight
    t_s: {uniform: [5, 15]}
    mass: {uniform: [0, 15], unit: pct}
  gust_W: {sigma_N: {uniform: [0, 1.0]}, correlation_time_s: 0.5, random_seed: true}
limits:
  max_position_rms_last_half_m: 0.10
  max_attitude_rms_last_half: 0.10
  max_tilt_deg: 60
