# A small tuning problem for the MPI test: 3 training and 4 held-out runs (odd
# and even counts over 2 ranks), one estimated-state trajectory, a contender.
schema: quadsmc.tuning/1
name: mpi_small
parameters:
  - {gain: outer.k, axes: xy, lower: 0.3, upper: 5}
  - {gain: outer.c, axes: xy, lower: 0.3, upper: 5}
training:
  trajectories:
    - {scenario: circle, duration_s: 4}
    - {scenario: helix, duration_s: 4}
    - {scenario: experiment_helix_ranges, duration_s: 3, seeds: [1]}
validation:
  trajectories: [{scenario: rectangle, duration_s: 4}]
  cases: [{name: nominal}, {name: push, disturbances: [{type: mass_step, t_s: 1, delta_kg: 0.3}]}]
  monte_carlo: {samples: 1, include_nominal: true, seed: 5, mass_pct: 10}
constraints: {max_tilt_deg: 40}
search:
  restarts: 0
  convergence_rounds: 1
  stages: [{algorithm: LN_SBPLX, max_evaluations: 8}]
compare:
  searches: 2
  contenders:
    - start_gains: paper_pd
      parameters: [{gain: outer.kp, axes: all, lower: 2, upper: 50}]
report: {sensitivity: true, plots: false}
