# Samples of three bases: hover_pd and circle fly in batch lanes (two batch
# groups: their durations differ), hover_pd_dopri5 with the scalar simulator.
schema: quadsmc.sweep/1
seed: 5
samples: 21
scenarios: [hover_pd.yaml, hover_pd_dopri5.yaml, circle]
gains: paper_pd
vary:
  mass: {uniform: [-20, 20], unit: pct}
  gust_W: {sigma_N: {uniform: [0, 0.5]}, correlation_time_s: 0.3, random_seed: true}
limits: {max_position_rms_last_half_m: 0.05}
