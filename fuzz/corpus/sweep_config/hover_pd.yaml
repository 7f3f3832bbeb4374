# Hover at (0, 0, 1) on PD+PD: under a true-mass deviation delta m the PD law
# settles where kp e_z balances the missing weight, |e_z| = |delta m| g / (m kp).
name: hover_pd
vehicle: paper_table1
controller: pd
gains: paper_pd
duration_s: 8
trajectory: {type: step, from_m: [0, 0, 1], to_m: [0, 0, 1], t_step_s: 0}
initial_state: {position_m: [0, 0, 1]}
