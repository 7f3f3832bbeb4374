# hover_pd.yaml with the adaptive integrator: a base scenario the batched engine
# does not run, so that a sweep mixes batch lanes and scalar runs.
name: hover_pd_dopri5
vehicle: paper_table1
controller: pd
gains: paper_pd
duration_s: 8
integrator: {type: dopri5}
trajectory: {type: step, from_m: [0, 0, 1], to_m: [0, 0, 1], t_step_s: 0}
initial_state: {position_m: [0, 0, 1]}
