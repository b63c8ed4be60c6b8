# The parameters of the EMA digital twin with their defaults, in the ROS 2
# parameter-file layout: a file to start your own from. The twin takes its
# defaults from its code (`ModelParams::default`, `NodeParams::default`); a
# test keeps this file equal to them. A file given with `--params FILE`
# (offline commands) or `--ros-args --params-file FILE` (node and offline
# commands) needs only the keys it changes; `-p key=value` / `-p key:=value`
# override single dotted keys. The section `/**/ema_twin` applies to a twin in
# any namespace (rcl rules; `/left/ema_twin:` would apply to one only).
# SI units (REP-103). [A#] tags refer to docs/model-spec.md's assumptions;
# docs/model.md lists them all.
/**/ema_twin:
  ros__parameters:
    sim:
      ts: 1.0e-4            # control sample time Ts [s] (Table 4)
      substeps: 1           # plant steps per Ts, h = Ts/substeps (see `ema_twin converge`)
      seed: 1               # seed of every random stream
    motor:                  # Table 3
      l: 0.015              # phase inductance [H]
      r: 1.53               # phase resistance at 20 degC [ohm]
      lambda_m: 0.014       # flux linkage [N m/A]
      pole_pairs: 10
      j_m: 4.0e-5           # rotor inertia [kg m^2]
      t_sfm: 0.015          # sliding friction [N m]
      omega_sfm: 0.1        # Coulomb velocity of sat(w/w_sf) [rad/s] [A4]
      d_vfm: 1.0e-4         # viscous friction [N m s/rad]
      r_temp_coeff: 0.0     # R(T) = R (1 + a (T - 20)) [1/K] [A9]; 0 = constant R
      cogging_amplitudes: [0.001, 0.007, 0.002]   # T_hd,i [N m]
      cogging_indices: [10, 20, 24]               # n_hd,i
      cogging_phases: [0.0, 0.0, 0.0]             # [rad] [A3]
    drivetrain:
      tau_g: 500.0          # gear ratio
      theta_o_max: 0.14     # end of working stroke [rad]
      k_s_min: 1.15e4       # stiffness at |theta_o| = theta_o_max [N m/rad]
      gamma_k: 1.3e5        # stiffness curve [N m/rad^3]
      d_s: 2.6              # drivetrain damping, in contact only [N m s/rad]
      j_o: 0.06             # output inertia [kg m^2]
      t_sfo: 0.5            # output sliding friction [N m]
      omega_sfo: 1.0e-3     # output Coulomb velocity [rad/s] [A4]
      d_vfo: 0.1            # output viscous friction [N m s/rad]
      freeplay: 1.3e-3      # total freeplay eps_p [rad]
      gear_efficiency: 1.0  # [A5] ideal gear
      theta_stop: 0.157     # hard end stops [rad] [A6]
      k_stop: 1.0e6         # [N m/rad] [A6]
      d_stop: 1.0e3         # [N m s/rad] [A6]
    brakes:
      k_b: 150.0            # [N m/rad]
      d_b: 0.02             # [N m s/rad]
      engage_delay: 0.051   # t_FC - t_FD [s]
    inverter:
      v_dc: 28.0            # DC bus = Vmax [V]
      voltage_limit: per_axis   # per_axis | vector [A18]
      voltage_hold: rotor       # rotor | stationary: frame the voltage is held in over Ts [A19]
      damper_fitted: true
      r_d: 15.0             # BEMF damper resistance per phase [ohm] [A1]
      disabled_model: open_circuit  # [A2]
    thermal:                # [A9]
      c_th: 200.0           # [J/K]
      r_th: 1.5             # [K/W]
      t_amb: 20.0           # [degC]
      t_init: 20.0          # [degC]
    load:                   # Table 2; positive pushes the output toward +theta [A7]
      static_torque: -100.0
      harmonics_enabled: true
      harmonic_amplitudes: [2.0, 3.0, 15.0, 2.0, 2.0]     # [N m]
      harmonic_frequencies: [15.0, 20.0, 23.0, 30.0, 46.0] # [Hz]
      harmonic_phases: [0.0, 0.0, 0.0, 0.0, 0.0]          # [rad] [A3]
      random_enabled: false # band-limited noise [A8]
      random_rms: 1.5       # [N m] RMS
      random_f_low: 1.0     # [Hz]
      random_f_high: 100.0  # [Hz]
      extra_max: 1000.0     # largest accepted /ema/load_cmd [N m]
    sensors:                # Table 1, resolutions [A10]
      profile: quantised    # ideal | quantised | table1 [A10]
      current:        {range: 10.0, resolution: 0.0048828125, accuracy: 0.1, bias: 0.0, noise_sigma: 0.0}
      resolver:       {range: 3.141592653589793, resolution: 9.587379924285257e-5, accuracy: 6.0e-4, bias: 0.0, noise_sigma: 0.0}
      mon_encoder:    {range: 3.141592653589793, resolution: 3.834951969714103e-4, accuracy: 4.0e-4, bias: 0.0, noise_sigma: 0.0}
      output_encoder: {range: 0.157, resolution: 5.992112452678286e-6, accuracy: 1.7e-3, bias: 0.0, noise_sigma: 0.0}
      temperature:    {range: 1000.0, resolution: 0.5, accuracy: 1.0, bias: 0.0, noise_sigma: 0.0}
      speed_filter_fc: 1000.0   # [Hz] [A11]
      homing: expected_deformation  # expected_deformation | unloaded
    control:                # Table 4
      theta_cmd_max: 0.14   # [rad] [A12]
      theta_rate_max: 0.015 # [rad/s] [A12]
      position: {kp: 1.58e4, ki: 1.1e5, kaw: 0.69, limit: 100.0}
      speed:    {kp: 0.07, ki: 2.0, kaw: 0.28, limit: 4.0}
      current:  {kp: 2.78, ki: 4.1e3, kaw: 150.0, limit: 28.0}
      iq_max: 4.0           # [A]
    ses:                    # stiffness enhancement [A13]
      enabled: true
      k_ses: 1.0e3          # [A/(rad s)]
      a_ses: 1.02e3         # [rad/s]
      b_ses: 2.37e5         # [rad^2/s^2]
      delta_units: output_rad   # output_rad | motor_rad
    monitors:               # section 6; thresholds [A15]
      persistence: up_down  # up_down | reset [A14]
      osm_threshold: 0.0175 # [rad/s] (paper)
      osm_count: 250        # (paper)
      osm_filter: extended  # none (paper's six) | lowpass [A17] | extended (lowpass + [A21]-[A23]) [A20]
      osm_filter_hz: 0.3    # [Hz] [A17] (see docs/model.md: no false alarm in the Table 2 hold and 100 N m steps)
      over_current_threshold: 4.4
      over_current_count: 50
      currents_sum_threshold: 0.5
      currents_sum_count: 50
      mechanical_threshold: 0.015
      mechanical_count: 100
      position_threshold: 0.01
      position_count: 1000
      temperature_threshold: 120.0
      temperature_count: 100
      runaway_speed: 0.1    # [rad/s] speed away from the demand [A21]
      runaway_deviation: 0.004  # [rad] deviation beyond which the direction counts [A21]
      runaway_filter_hz: 5.0    # [Hz] low-pass on the speed before the test [A21]
      runaway_count: 50     # [A21]
      current_magnitude_threshold: 7.0  # [A] on |i_alpha_beta| [A22]
      current_magnitude_count: 50       # [A22]
      sustained_threshold: 0.007  # [rad] on the low-passed position error [A23]
      sustained_filter_hz: 2.0    # [Hz] low-pass on the position error [A23]
      sustained_count: 2000       # [A23]
      d_command_threshold: 5.0    # [V] on the d-axis law residual |z| [A24]
      d_command_tau: 0.005        # [s] accumulation time of the residual [A24]
      d_command_limit_margin: 1.0 # [V] within this of the voltage limit = saturated [A24]
      d_command_count: 20         # [A24]
    initial:
      theta_o: 0.0          # start (static equilibrium) and first command [rad]
    scenario:               # section 7.3 failure transient
      theta_o: 0.14         # commanded deflection [rad]
      hardover: given       # given | random
      vq_f: -28.0           # [V] [A16]
      vd_f: 0.0             # [V]
      hardover_seed: 1
      t_end: 0.2            # [s] after t_FI = 0
      settle: 0.0           # [s] settled-hold pre-roll before t_FI (0 = static equilibrium start)
    node:                   # the ROS 2 node (ema_twin run)
      publish_rate: 1000.0  # state topics [Hz]
      time_mode: realtime   # realtime | fast | scaled
      time_scale: 1.0       # with scaled: twin seconds per wall second
      joint_prefix: ""      # prefix of the joint names ema_motor / ema_output
      frame_id: ""          # header.frame_id of the state topics
      hardware_id: ema_twin # diagnostics hardware_id
      diagnostics_period: 1.0   # [s]
      spin_before_deadline: 0.0002  # [s] spun, not slept, before each publish deadline
      sched_priority: 0     # SCHED_FIFO 1..99 for the model thread and DDS loop; 0 = normal
      cpu_affinity: -1      # CPU of the model thread; -1 = any
