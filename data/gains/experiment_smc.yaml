# Written by quadsmc tune; readable by `quadsmc simulate --gains` and `quadsmc export --gains`.
# SMC+SMC gains for flight on estimated state, as written by
#   quadsmc tune --config data/tuning/estimated_state.yaml --out out/tune_est
# (2-core x86_64 VM, 2 threads, 91 s; docs/tuning.md, "Tuning on estimated state"). Built in
# as `experiment_smc`: the tightly coupled experiment flies all 12 test seeds with them.
schema: quadsmc.gains/1
controller: smc
outer:
  c: [3.7592636886545305, 3.7592636886545305, 9.6906912066988333]
  k: [0.9958662595394453, 0.9958662595394453, 0.49724472731938335]
  eta: [6.0548105213290038, 6.0548105213290038, 4.1188959064577952]
  phi: [0.77954600431478527, 0.77954600431478527, 0.18243215515043346]
inner:
  beta: [9.4792517595351953, 9.4792517595351953, 9.4792517595351953]
  lambda: [31.649053645643608, 31.649053645643608, 31.649053645643608]
  gamma: [0.10000000000000001, 0.10000000000000001, 0.10000000000000001]
  phi: [0.10000000000000001, 0.10000000000000001, 0.10000000000000001]
  epsilon: 0.5
provenance:
  tool: quadsmc tune
  tool_version: 0.1.0
  config: data/tuning/estimated_state.yaml
  config_hash: fnv1a64:7f6ecedee60c6d54
  seed: 1
  start_gains: paper_smc
  algorithm:
    - name: GN_ISRES
      evaluations: 149
      constraints: nlopt
      stop: max evaluations reached
    - name: LN_COBYLA
      evaluations: 100
      constraints: nlopt
      stop: max evaluations reached
  evaluations: 250
  replayed_from_history: 0
  interrupted: false
  threads: 2
  wall_time_s: 91.083239652000003
  training_scenarios: [experiment_helix_ranges/nominal/seed1, experiment_helix_ranges/nominal/seed2, experiment_helix_ranges/nominal/seed3, experiment_helix_ranges/case1/seed1, experiment_helix_ranges/case1/seed2, experiment_helix_ranges/case1/seed3]
validation:
  beats_start: true
  verdict: pass
  verdict_text: "the tuned gains BEAT the start gains on the held-out set: tuned 10.4 vs start 175 (penalised cost; constraint violation 0.855 vs 9.96)"
  held_out_scenarios: [experiment_helix_ranges/nominal/seed100, experiment_helix_ranges/nominal/seed101, experiment_helix_ranges/nominal/seed102, experiment_helix_ranges/nominal/seed103, experiment_helix_ranges/payload/seed100, experiment_helix_ranges/payload/seed101, experiment_helix_ranges/payload/seed102, experiment_helix_ranges/payload/seed103, experiment_helix_position/nominal/seed100, experiment_helix_position/nominal/seed101, experiment_helix_position/payload/seed100, experiment_helix_position/payload/seed101]
  start:
    objective: 75.35257750000001
    penalised: 174.96556200525617
    violation: 9.9612984505256161
    diverged_runs: 5
    mean_terms:
      position: 1
      attitude: 1
      effort: 1
      chattering: 1
      saturation: 0
      settling: 0.91561428571428582
      late: 1
    constraints:
      max_tilt_deg: 2.2991121709584847
      max_thrust_ratio: 1.8608
      max_moment_Nm: 3.9405862795671309
      max_saturation_share: 1.8608
  tuned:
    objective: 1.8559888453376168
    penalised: 10.404697389178514
    violation: 0.85487085438408972
    diverged_runs: 0
    mean_terms:
      position: 0.51375691901411402
      attitude: 0.29294175494830049
      effort: 0.10406104035159441
      chattering: 0.46633407126034349
      saturation: 0
      settling: 0.46996250000000006
      late: 1.2081275697532456
    constraints:
      max_tilt_deg: 0.2074834296162833
      max_thrust_ratio: -0.14864378445999404
      max_moment_Nm: 0.64738742476780642
      max_saturation_share: -1
cost:
  aggregate: mean
  tracking: iae
  normalised_by: paper_smc
  training_start:
    objective: 77.337309444444443
    penalised: 173.45397212008959
    violation: 9.6116662675645141
    diverged_runs: 3
    mean_terms:
      position: 1
      attitude: 1
      effort: 1
      chattering: 1
      saturation: 0
      settling: 0.9961888888888889
      late: 1
    constraints:
      max_tilt_deg: 1.58555
      max_thrust_ratio: 1.58555
      max_moment_Nm: 4.8550162675645154
      max_saturation_share: 1.58555
  training_tuned:
    objective: 1.0404838624691222
    penalised: 1.0404838624691222
    violation: 0
    diverged_runs: 0
    mean_terms:
      position: 0.11050822659155501
      attitude: 0.079066770749223483
      effort: 0.027332488669663851
      chattering: 0.24925316156185881
      saturation: 0
      settling: 0.21475555555555556
      late: 0.87885744366059093
    constraints:
      max_tilt_deg: -0.00032646012741976982
      max_thrust_ratio: -0.1487731347627067
      max_moment_Nm: -0.35039734641802378
      max_saturation_share: -1
