# Written by quadsmc tune; readable by `quadsmc simulate --gains` and `quadsmc export --gains`.
# SMC+SMC gains for flight on estimated state, as written by
#   quadsmc tune --config data/tuning/estimated_state.yaml --out out/tune_est
# (2-core x86_64 VM, 2 threads; docs/tuning.md, "Tuning on estimated state"). Built in as
# `experiment_smc`; `quadsmc export --gains experiment_smc` flies the held-out scenarios below.
schema: quadsmc.gains/1
controller: smc
outer:
  c: [5.869592975405336, 5.869592975405336, 2.3471614353044132]
  k: [3.0302904850590813, 3.0302904850590813, 1.619385584362969]
  eta: [0.57507818413279932, 0.57507818413279932, 7.0418258395843054]
  phi: [0.82564744561108727, 0.82564744561108727, 0.17887454043555462]
inner:
  beta: [38.740477344330401, 38.740477344330401, 38.740477344330401]
  lambda: [15.204385328698617, 15.204385328698617, 15.204385328698617]
  gamma: [0.10000000000000001, 0.10000000000000001, 0.10000000000000001]
  phi: [0.10000000000000001, 0.10000000000000001, 0.10000000000000001]
  epsilon: 0.5
provenance:
  tool: quadsmc tune
  tool_version: 0.1.0
  config: data/tuning/estimated_state.yaml
  config_hash: fnv1a64:a65558bde9c87145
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
  wall_time_s: 59.559228802
  training_scenarios: [experiment_helix_ranges/nominal/seed1, experiment_helix_ranges/nominal/seed2, experiment_helix_ranges/nominal/seed3, experiment_helix_ranges/case1/seed1, experiment_helix_ranges/case1/seed2, experiment_helix_ranges/case1/seed3]
validation:
  beats_start: true
  verdict: pass
  verdict_text: "the tuned gains BEAT the start gains on the held-out set: tuned 4.43 vs start 10.27 (penalised cost; constraint violation 0.334 vs 0.79)"
  held_out_scenarios: [experiment_helix_ranges/nominal/seed100, experiment_helix_ranges/nominal/seed101, experiment_helix_ranges/nominal/seed102, experiment_helix_ranges/nominal/seed103, experiment_helix_ranges/payload/seed100, experiment_helix_ranges/payload/seed101, experiment_helix_ranges/payload/seed102, experiment_helix_ranges/payload/seed103, experiment_helix_position/nominal/seed100, experiment_helix_position/nominal/seed101, experiment_helix_position/payload/seed100, experiment_helix_position/payload/seed101]
  limits:
    max_position_rms_last_half_m: 0.2
    max_attitude_rms_last_half: 0.1
    max_tilt_deg: 60
  limits_met: true
  vehicle:
    name: "paper_table1"
    mass_kg: 2
    arm_length_m: 0.2
    inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
    drag_Ns_per_m: [0.012, 0.012, 0.012]
    yaw_moment_per_thrust_m: 0.016
    gravity_mps2: 9.81
    motors:
      limits: false
      thrust_min_N: 0
  scenarios:
    - name: experiment_helix_ranges/nominal/seed100
      scenario:
        name: "experiment_helix_ranges/nominal/seed100"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 100
          estimator: ekf_ranges
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_ranges/nominal/seed101
      scenario:
        name: "experiment_helix_ranges/nominal/seed101"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 101
          estimator: ekf_ranges
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_ranges/nominal/seed102
      scenario:
        name: "experiment_helix_ranges/nominal/seed102"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 102
          estimator: ekf_ranges
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_ranges/nominal/seed103
      scenario:
        name: "experiment_helix_ranges/nominal/seed103"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 103
          estimator: ekf_ranges
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_ranges/payload/seed100
      scenario:
        name: "experiment_helix_ranges/payload/seed100"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        disturbances:
          - type: mass_step
            t_s: 6
            delta_kg: 0.4
          - type: force_W
            shape: sin
            amplitude_N: [0.2, 0.2, 0.1]
            omega_radps: 0.5
            phase_rad: 0
            t_start_s: 10
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 100
          estimator: ekf_ranges
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_ranges/payload/seed101
      scenario:
        name: "experiment_helix_ranges/payload/seed101"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        disturbances:
          - type: mass_step
            t_s: 6
            delta_kg: 0.4
          - type: force_W
            shape: sin
            amplitude_N: [0.2, 0.2, 0.1]
            omega_radps: 0.5
            phase_rad: 0
            t_start_s: 10
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 101
          estimator: ekf_ranges
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_ranges/payload/seed102
      scenario:
        name: "experiment_helix_ranges/payload/seed102"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        disturbances:
          - type: mass_step
            t_s: 6
            delta_kg: 0.4
          - type: force_W
            shape: sin
            amplitude_N: [0.2, 0.2, 0.1]
            omega_radps: 0.5
            phase_rad: 0
            t_start_s: 10
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 102
          estimator: ekf_ranges
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_ranges/payload/seed103
      scenario:
        name: "experiment_helix_ranges/payload/seed103"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        disturbances:
          - type: mass_step
            t_s: 6
            delta_kg: 0.4
          - type: force_W
            shape: sin
            amplitude_N: [0.2, 0.2, 0.1]
            omega_radps: 0.5
            phase_rad: 0
            t_start_s: 10
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 103
          estimator: ekf_ranges
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_position/nominal/seed100
      scenario:
        name: "experiment_helix_position/nominal/seed100"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 100
          estimator: ekf_position
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_position/nominal/seed101
      scenario:
        name: "experiment_helix_position/nominal/seed101"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 101
          estimator: ekf_position
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_position/payload/seed100
      scenario:
        name: "experiment_helix_position/payload/seed100"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        disturbances:
          - type: mass_step
            t_s: 6
            delta_kg: 0.4
          - type: force_W
            shape: sin
            amplitude_N: [0.2, 0.2, 0.1]
            omega_radps: 0.5
            phase_rad: 0
            t_start_s: 10
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 100
          estimator: ekf_position
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
    - name: experiment_helix_position/payload/seed101
      scenario:
        name: "experiment_helix_position/payload/seed101"
        vehicle:
          name: "paper_table1"
          mass_kg: 2
          arm_length_m: 0.2
          inertia_kgm2: [[1.25, 0, 0], [0, 1.25, 0], [0, 0, 2.5]]
          drag_Ns_per_m: [0.012, 0.012, 0.012]
          yaw_moment_per_thrust_m: 0.016
          gravity_mps2: 9.81
          motors:
            limits: false
            thrust_min_N: 0
        controller: smc
        duration_s: 20
        rates:
          outer_hz: 100
          inner_hz: 1000
          substeps: 1
        integrator:
          type: rk4
          abs_tol: 1e-10
          rel_tol: 1e-10
        attitude_reference:
          rates: numerical
          filter_time_constant_s: 0.005
          between_updates: propagate
        trajectory:
          type: helix
          radius_m: 1
          omega_radps: 1
          z0_m: 1
          climb_mps: 0.2
          yaw_rate_radps: 3.14159265358979
          name: "helix"
        initial_state:
          position_m: [0, 0, 0]
          velocity_mps: [0, 0, 0]
          R_WB: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
          angular_velocity_radps: [0, 0, 0]
        disturbances:
          - type: mass_step
            t_s: 6
            delta_kg: 0.4
          - type: force_W
            shape: sin
            amplitude_N: [0.2, 0.2, 0.1]
            omega_radps: 0.5
            phase_rad: 0
            t_start_s: 10
        divergence:
          max_tilt_rad: 2.6179938779914944
          max_position_error_m: 20
          max_angular_rate_radps: 200
        metrics:
          settle_band_m: 0.05
          within_band_m: 0.2
        allow_improper_reference: false
        state: estimated
        estimation:
          seed: 101
          estimator: ekf_position
          attitude: complementary
          sensors:
            imu:
              rate_hz: 1000
              random_turn_on_bias: true
              gyro:
                full_scale: 17.453292519943293
                lsb: 0.0005235987755982988
                noise_density: 8.726646259971648e-05
                bias_random_walk: 3e-05
                initial_bias_sigma: 0.017453292519943295
              accel:
                full_scale: 78.4532
                lsb: 0.00196133
                noise_density: 0.00392266
                bias_random_walk: 0.001
                initial_bias_sigma: 0.05
            uwb:
              rate_hz: 100
              schedule: simultaneous
              noise_variance_m2: 0.018
              dropout_probability: 0
              nlos_probability: 0
              nlos_scale_m: 0.3
              nlos_shape: 2
              tag_offset_m: [0, 0, 0]
              anchors:
                - id: 0
                  position_m: [-3, -3, 0]
                  range_bias_m: 0
                - id: 1
                  position_m: [-3, 3, 0]
                  range_bias_m: 0
                - id: 2
                  position_m: [3, 3, 0]
                  range_bias_m: 0
                - id: 3
                  position_m: [3, -3, 0]
                  range_bias_m: 0
            magnetometer:
              enabled: true
              field_direction_W: [1, 0, 0]
              noise_sigma: 0.005
          range_kf:
            process_variance_m2: 1e-04
            measurement_variance_m2: 0.018
          complementary:
            k_p: 1
            k_i: 0.05
            k_acc: 1
            k_mag: 1
            accel_gate: 0.2
            max_bias_radps: 0.2
          initial_sigmas:
            p_m: 0.05
            v_mps: 0.05
            theta_rad: 0.01
            b_a_mps2: 0.1
            b_g_radps: 0.02
          multilateration_range_sigma_m: 0.1341640786499874
          gate_probability: 0.999
          flight_log:
            anchor_prior_sigma_m: 0.1
  start:
    objective: 2.3782740277777781
    penalised: 10.273556126073194
    violation: 0.78952820982954153
    diverged_runs: 0
    mean_terms:
      position: 1
      attitude: 1
      effort: 1
      chattering: 1
      saturation: 0
      settling: 0.78274027777777799
      late: 1
    constraints:
      max_tilt_deg: 0.33302438122030997
      max_thrust_ratio: -0.31165097789624041
      max_moment_Nm: 0.45650382860923155
      max_saturation_share: -1
  tuned:
    objective: 1.0885026148673038
    penalised: 4.4297138810668031
    violation: 0.33412112661994997
    diverged_runs: 0
    mean_terms:
      position: 0.55105473170481811
      attitude: 0.16628264222579217
      effort: 0.076571301094620695
      chattering: 0.60855829745790557
      saturation: 0
      settling: 0.47619305555555563
      late: 0.42231556923414532
    constraints:
      max_tilt_deg: -0.083585074073629251
      max_thrust_ratio: -0.0019259947619648665
      max_moment_Nm: 0.33412112661994997
      max_saturation_share: -1
cost:
  aggregate: mean
  tracking: iae
  normalised_by: paper_smc
  training_start:
    objective: 23.643478611111107
    penalised: 75.621478611111115
    violation: 5.1978
    diverged_runs: 1
    mean_terms:
      position: 1
      attitude: 1
      effort: 1
      chattering: 1
      saturation: 0
      settling: 0.83174333333333339
      late: 1
    constraints:
      max_tilt_deg: 1.29945
      max_thrust_ratio: 1.29945
      max_moment_Nm: 1.29945
      max_saturation_share: 1.29945
  training_tuned:
    objective: 0.56121532158353693
    penalised: 0.56121532158353693
    violation: 0
    diverged_runs: 0
    mean_terms:
      position: 0.275720568275584
      attitude: 0.079130431470297677
      effort: 0.055669255931086466
      chattering: 0.4599735566901037
      saturation: 0
      settling: 0.26940277777777782
      late: 0.2169462486050561
    constraints:
      max_tilt_deg: -0.005237722070410844
      max_thrust_ratio: -0.000458101441055625
      max_moment_Nm: -0.28032092170981404
      max_saturation_share: -1
