# Uniform +-20 % true mass on the PD hover; the late position RMS is then
# uniform on [0, 0.2 g / kp] and passes below half of that with probability 1/2.
schema: quadsmc.sweep/1
seed: 3
samples: 200
scenarios: [hover_pd.yaml]
vary:
  mass: {uniform: [-20, 20], unit: pct}
limits: {max_position_rms_last_half_m: 0.0545, max_attitude_rms_last_half: 0.1, max_tilt_deg: 60}
