# Every parameter of model_aided_nav's node graph, with its default: a ROS 2 parameter file
# (--ros-args --params-file) and a navigation YAML (model-aided-nav run --config) at once.
# Copy it, keep the keys your vehicle changes, delete the rest. Each key's comment gives its
# meaning, [unit], range and choices; "live": a running node takes a change of it (ROS
# SetParameters), the others are read at start. ~ means "not set". Frames: mountings are
# the sensor frame in base_link (FLU, as TF), the filter's body axes FRD, the map NED or ENU
# (interfaces.output_convention). Written by `model-aided-nav config`; a test keeps it in
# step with the code.
/**:
  ros__parameters:
    interfaces:
      # REP-145 FLU by default; one of ['flu', 'frd']
      imu_convention: "flu"
      # one of ['flu', 'frd']
      dvl_convention: "flu"
      # one of ['enu', 'ned']
      compass_convention: "enu"
      # one of ['enu', 'ned']
      output_convention: "enu"
      # [kg/m3]; range [990.0, 1050.0]
      water_density_kg_m3: 1025.0
      # [Pa]; range [80000.0, 110000.0]
      atmosphere_pa: 101325.0
      # for pressure to depth [m/s2]; range [9.7, 9.9]
      gravity_m_s2: 9.80665
      # map origin lat (deg), lon (deg), h (m); default: the bag's, or the first fix
      datum_deg_m: ~
      # vehicle file (config/vehicles name, or a path, relative to the navigation YAML's folder):
      # actuator joint names and fin mixing, and the 3-DOF model
      vehicle: "remus100"
      # the fins and the thruster in messages of their own: an actuator's latest value completes
      # another's message within this time [s]; range [0.0, inf]
      actuator_hold_s: 1.0
      # the point a log's truth (sim/ground_truth) refers to, in base_link (FLU): for
      # --init-from-truth and evaluation [m]
      truth_translation_m: [0.0, 0.0, 0.0]
      # REP-105 map frame of the fused solution (nav/odometry, nav/current); default map, or
      # map_ned
      map_frame: ~
      # REP-105 odom frame of ins/odometry (continuous); default odom, or odom_ned
      odom_frame: ~
      # the body frame of every output; default base_link, or base_link_frd
      base_link_frame: ~
    init:
      # one of ['fix', 'parameter']
      position: "fix"
      # one of ['compass', 'gyrocompass', 'parameter']
      heading: "compass"
      # specific force averaged over [s]; range [0.01, inf]
      leveling_s: 1.0
      # without a DVL sample to start from [m/s]; range [0.01, inf]
      velocity_sigma_m_s: 2.0
      # with position: parameter; lat (deg), lon (deg), h (m, up)
      position_deg_m: ~
      # of position_deg_m [m]; range [0.01, inf]
      position_sigma_m: 10.0
      # with heading: parameter [deg]
      heading_deg: ~
      # of heading_deg [deg]; range [0.001, inf]
      heading_sigma_deg: 5.0
      # stationary averaging window [s]; range [1.0, inf]
      gyrocompass_s: 120.0
      # larger rate spread: not stationary [deg/s]; range [0.0, inf]
      stationary_rate_deg_s: 0.05
      # larger specific-force spread: not stationary [m/s2]; range [0.0, inf]
      stationary_accel_m_s2: 0.05
    fusion:
      imu:
        # imu_link in base_link; the filter navigates this point and reports base_link
        mounting:
          # origin of the sensor frame in base_link (FLU: x forward, y port, z up) [m]
          translation_m: [0.0, 0.0, 0.0]
          # orientation of the sensor axes in base_link, as TF: v_base = R v_sensor
          quaternion_xyzw: ~
          # the same rotation as roll, pitch, yaw about base_link x, y, z (instead of
          # quaternion_xyzw) [deg]
          rpy_deg: ~
        # angle random walk, x y z of the body (FRD) [deg/sqrt(h)]; range [0.0, inf]
        gyro_arw_deg_rt_h: [0.003, 0.003, 0.003]
        # velocity random walk, x y z [m/s/sqrt(h)]; range [0.0, inf]
        accel_vrw_m_s_rt_h: [0.001, 0.001, 0.001]
        # Gauss-Markov σ of the gyro biases (their drift) [deg/h]; range [0.0, inf]
        gyro_bias_deg_h: [0.005, 0.005, 0.005]
        # [s]; range [1.0, inf]
        gyro_bias_tau_s: 3600.0
        # initial 1σ of the gyro biases (turn-on bias); default: gyro_bias_deg_h [deg/h]; range
        # [0.0, inf]
        gyro_bias_initial_deg_h: ~
        # Gauss-Markov σ of the accelerometer biases [ug]; range [0.0, inf]
        accel_bias_ug: [30.0, 30.0, 30.0]
        # [s]; range [1.0, inf]
        accel_bias_tau_s: 3600.0
        # initial 1σ of the accelerometer biases; default: accel_bias_ug [ug]; range [0.0, inf]
        accel_bias_initial_ug: ~
        # nominal sample rate [Hz]; range [1.0, inf]
        rate_hz: 100.0
        # the gyros sense the earth's rotation (ω_ib); false for rates derived from an AHRS
        # attitude, as low-cost vehicles log them: the rate w.r.t. n over the interval to the
        # stamp (the earth and transport rates are added, the rate held over it)
        earth_rate: true
        # longer gaps are bridged and reported; a lone sample stamped this far ahead is a wild
        # stamp [s]; range [0.001, inf]
        gap_s: 0.5
        # while a gap is bridged: attitude random walk of the motion the held sample misses
        # [deg/sqrt(s)]; range [0.0, inf]
        gap_attitude_rw_deg_rt_s: 1.0
        # the same, of velocity [m/s/sqrt(s)]; range [0.0, inf]
        gap_velocity_rw_m_s_rt_s: 0.1
        # a longer gap is not bridged: the filter starts again as at start-up (a clock step, a
        # stall the INS cannot carry) [s]; range [0.001, inf]
        max_bridge_s: 120.0
      dvl:
        # dvl_link (the frame of its velocities) in base_link
        mounting:
          # origin of the sensor frame in base_link (FLU: x forward, y port, z up) [m]
          translation_m: [-0.3, 0.0, -0.08]
          # orientation of the sensor axes in base_link, as TF: v_base = R v_sensor
          quaternion_xyzw: ~
          # the same rotation as roll, pitch, yaw about base_link x, y, z (instead of
          # quaternion_xyzw) [deg]
          rpy_deg: ~
        # noise of a measurement: the message's covariance (message), the configured sigma
        # (config), or the message's with each axis at least the floor (max: drivers report their
        # own noise, not lever-arm, time-sync or misalignment errors); a message without one, or
        # with a malformed one, gets the configured sigma; one of ['message', 'config', 'max']
        covariance: "max"
        # 1σ per axis (see covariance) [m/s]; range [0.0001, inf]; live
        sigma_m_s: 0.01
        # least 1σ per axis with max [m/s]; range [0.0, inf]; live
        floor_m_s: 0.005
        # faster samples are rejected [m/s]; range [0.1, inf]
        max_speed_m_s: 5.0
        # initial 1σ of the scale error [-]; range [0.0, inf]
        scale_sigma: 0.005
        # initial 1σ per axis [deg]; range [0.0, inf]
        misalignment_sigma_deg: 0.5
        gate:
          # probability that a good sample passes [-]; range [0.5, 1.0]; live
          probability: 0.9999
          # this many rejections in a row, and the filter has lost the sensor: the DVL, depth and
          # fixes re-initialize what they observe, the others are taken with their noise inflated
          # to the gate; range [1, inf]
          reacquire_after: 10
          # samples of the windowed NIS (and, for fixes, innovation mean); a DVL, depth or fix
          # window above its band (a fix window biased) also re-initializes; range [2, inf]
          window: 20
          # two-sided band of the windowed NIS [-]; range [0.5, 0.999999999999]
          window_probability: 0.9999
      depth:
        # the pressure port in base_link (its rotation is not used)
        mounting:
          # origin of the sensor frame in base_link (FLU: x forward, y port, z up) [m]
          translation_m: [0.1, 0.0, 0.05]
          # orientation of the sensor axes in base_link, as TF: v_base = R v_sensor
          quaternion_xyzw: ~
          # the same rotation as roll, pitch, yaw about base_link x, y, z (instead of
          # quaternion_xyzw) [deg]
          rpy_deg: ~
        # height of the water surface above the WGS-84 ellipsoid, which depths are below: the
        # geoid height at sea, the altitude of a lake [m]
        surface_height_m: 0.0
        # noise of a measurement: the message's covariance (message), the configured sigma
        # (config), or the message's with each axis at least the floor (max: drivers report their
        # own noise, not lever-arm, time-sync or misalignment errors); a message without one, or
        # with a malformed one, gets the configured sigma; one of ['message', 'config', 'max']
        covariance: "max"
        # 1σ (see covariance) [m]; range [0.0001, inf]; live
        sigma_m: 0.05
        # least 1σ with max [m]; range [0.0, inf]; live
        floor_m: 0.01
        gate:
          # probability that a good sample passes [-]; range [0.5, 1.0]; live
          probability: 0.9999
          # this many rejections in a row, and the filter has lost the sensor: the DVL, depth and
          # fixes re-initialize what they observe, the others are taken with their noise inflated
          # to the gate; range [1, inf]
          reacquire_after: 10
          # samples of the windowed NIS (and, for fixes, innovation mean); a DVL, depth or fix
          # window above its band (a fix window biased) also re-initializes; range [2, inf]
          window: 20
          # two-sided band of the windowed NIS [-]; range [0.5, 0.999999999999]
          window_probability: 0.9999
      fix:
        # the USBL transponder or GNSS antenna in base_link (its rotation is not used)
        mounting:
          # origin of the sensor frame in base_link (FLU: x forward, y port, z up) [m]
          translation_m: [0.3, 0.0, 0.1]
          # orientation of the sensor axes in base_link, as TF: v_base = R v_sensor
          quaternion_xyzw: ~
          # the same rotation as roll, pitch, yaw about base_link x, y, z (instead of
          # quaternion_xyzw) [deg]
          rpy_deg: ~
        # noise of a measurement: the message's covariance (message), the configured sigma
        # (config), or the message's with each axis at least the floor (max: drivers report their
        # own noise, not lever-arm, time-sync or misalignment errors); a message without one, or
        # with a malformed one, gets the configured sigma; one of ['message', 'config', 'max']
        covariance: "max"
        # 1σ per axis (see covariance) [m]; range [0.001, inf]; live
        sigma_m: 2.0
        # least 1σ per axis with max [m]; range [0.0, inf]; live
        floor_m: 0.1
        gate:
          # probability that a good sample passes [-]; range [0.5, 1.0]; live
          probability: 0.999
          # this many rejections in a row, and the filter has lost the sensor: the DVL, depth and
          # fixes re-initialize what they observe, the others are taken with their noise inflated
          # to the gate; range [1, inf]
          reacquire_after: 5
          # samples of the windowed NIS (and, for fixes, innovation mean); a DVL, depth or fix
          # window above its band (a fix window biased) also re-initializes; range [2, inf]
          window: 10
          # two-sided band of the windowed NIS [-]; range [0.5, 0.999999999999]
          window_probability: 0.9999
      heading:
        enabled: true
        # compass_link (the frame whose orientation it reports) in base_link (its translation is
        # not used)
        mounting:
          # origin of the sensor frame in base_link (FLU: x forward, y port, z up) [m]
          translation_m: [0.0, 0.0, 0.0]
          # orientation of the sensor axes in base_link, as TF: v_base = R v_sensor
          quaternion_xyzw: ~
          # the same rotation as roll, pitch, yaw about base_link x, y, z (instead of
          # quaternion_xyzw) [deg]
          rpy_deg: ~
        # noise of a measurement: the message's covariance (message), the configured sigma
        # (config), or the message's with each axis at least the floor (max: drivers report their
        # own noise, not lever-arm, time-sync or misalignment errors); a message without one, or
        # with a malformed one, gets the configured sigma; one of ['message', 'config', 'max']
        covariance: "max"
        # 1σ (see covariance) [deg]; range [0.001, inf]; live
        sigma_deg: 2.0
        # least 1σ with max [deg]; range [0.0, inf]; live
        floor_deg: 0.3
        # declination / mounting yaw to add [deg]
        offset_deg: 0.0
        # initial 1σ of an unknown constant compass offset, estimated (fixes and DVL make heading
        # observable in motion); 0: none [deg]; range [0.0, inf]
        offset_sigma_deg: 1.0
        # 1σ growth of that offset per hour [deg]; range [0.0, inf]
        offset_drift_deg_h: 0.05
        gate:
          # probability that a good sample passes [-]; range [0.5, 1.0]; live
          probability: 0.9999
          # this many rejections in a row, and the filter has lost the sensor: the DVL, depth and
          # fixes re-initialize what they observe, the others are taken with their noise inflated
          # to the gate; range [1, inf]
          reacquire_after: 10
          # samples of the windowed NIS (and, for fixes, innovation mean); a DVL, depth or fix
          # window above its band (a fix window biased) also re-initializes; range [2, inf]
          window: 20
          # two-sided band of the windowed NIS [-]; range [0.5, 0.999999999999]
          window_probability: 0.9999
      model:
        # noise of a measurement: the message's covariance (message), the configured sigma
        # (config), or the message's with each axis at least the floor (max: drivers report their
        # own noise, not lever-arm, time-sync or misalignment errors); a message without one, or
        # with a malformed one, gets the configured sigma (the model nodes publish the identified
        # model's error); one of ['message', 'config', 'max']
        covariance: "message"
        # white noise ξ (see covariance) [m/s]; range [0.0001, inf]; live
        sigma_m_s: [0.03, 0.03, 0.1]
        # least ξ with max [m/s]; range [0.0, inf]; live
        floor_m_s: [0.0, 0.0, 0.0]
        gate:
          # probability that a good sample passes [-]; range [0.5, 1.0]; live
          probability: 0.9999
          # this many rejections in a row, and the filter has lost the sensor: the DVL, depth and
          # fixes re-initialize what they observe, the others are taken with their noise inflated
          # to the gate; range [1, inf]
          reacquire_after: 10
          # samples of the windowed NIS (and, for fixes, innovation mean); a DVL, depth or fix
          # window above its band (a fix window biased) also re-initializes; range [2, inf]
          window: 20
          # two-sided band of the windowed NIS [-]; range [0.5, 0.999999999999]
          window_probability: 0.9999
        # noise-level switching in manoeuvres (Algorithm 1)
        switching: true
        # a rudder beyond it is a manoeuvre (a turn) [deg]; range [0.0, inf]
        rudder_threshold_deg: 5.0
        # a change of the effective shaft speed beyond this fraction of the speed held before is a
        # manoeuvre (a speed step); null: not looked at; range [0.0, inf]
        shaft_step_fraction: 0.05
        # a pitch beyond it is a manoeuvre (a depth change); above the vehicle's trim; null: not
        # looked at [deg]; range [0.0, inf]
        pitch_threshold_deg: 5.0
        # inflated this long after a manoeuvre [s]; range [0.0, inf]
        settle_s: 30.0
        # Markov σ of Δv_wb^b in a manoeuvre; default: the vehicle file's identified error there
        # (model.manoeuvre_sigma_m_s), or 0.1, 0.1, 0.1 for a file identify did not write [m/s];
        # range [0.0, inf]
        inflated_model_sigma_m_s: ~
        # the manoeuvre's error as a Markov state of its own beside the steady one, its variance
        # added at the onset and driven only in a manoeuvre (the steady state keeps its σ and T);
        # false: the one state takes the manoeuvre's σ and T there (Algorithm 1)
        transient: false
        # Markov T of the manoeuvre's own error state (transient); default: the vehicle file's
        # identified correlation time there (model.manoeuvre_tau_s), or inflated_model_tau_s for a
        # file without one [s]; range [1.0, inf]
        transient_tau_s: ~
        # Markov T of Δv_wb^b in a manoeuvre [s]; range [1.0, inf]
        inflated_model_tau_s: [60.0, 60.0, 300.0]
        # white noise ξ in a manoeuvre, scaling the model's covariance by its ratio to sigma_m_s
        # [m/s]; range [0.0001, inf]
        inflated_sigma_m_s: [0.06, 0.06, 0.1]
        # least white noise ξ in a manoeuvre; 0: the scaled covariance alone [m/s]; range [0.0,
        # inf]
        inflated_floor_m_s: [0.0, 0.0, 0.0]
      colored:
        # Markov σ of the model's output error; default: the vehicle file's identified error
        # (model.sigma_m_s, identify's held-out RMS), or 0.02, 0.02, 0.1 for a file identify did
        # not write [m/s]; range [0.0, inf]
        model_sigma_m_s: ~
        # [s]; range [1.0, inf]
        model_tau_s: [1800.0, 1800.0, 600.0]
        # [m/s]; range [0.0, inf]
        current_sigma_m_s: [0.05, 0.05, 0.005]
        # [s]; range [1.0, inf]
        current_tau_s: [21600.0, 21600.0, 3600.0]
        # Markov σ of the horizontal current's trend; 0: none [m/s2]; range [0.0, inf]
        current_rate_sigma_m_s2: 0.0
        # correlation time of the current's trend [s]; range [1.0, inf]
        current_rate_tau_s: 3600.0
        # rate at which the current's trend turns, clockwise seen from above (north to east)
        # positive; 0: a trend that keeps its direction [deg/h]
        current_rate_turn_deg_h: 0.0
      initial:
        # [m]; range [0.001, inf]
        position_m: 5.0
        # [m/s]; range [0.0001, inf]
        velocity_m_s: 0.5
        # [deg]; range [0.0001, inf]
        tilt_deg: 0.5
        # [deg]; range [0.0001, inf]
        heading_deg: 2.0
      # oldest measurement that is applied [s]; range [0.1, inf]
      history_s: 20.0
      # a measurement stamped further ahead of the IMU, once the IMU has moved on, is rejected
      # [s]; range [0.0, inf]
      max_ahead_s: 5.0
      # P is propagated over up to this long with one transition matrix (and at every
      # measurement); 0: at every IMU step [s]; range [0.0, 1.0]
      covariance_period_s: 0.1
      # a measurement that arrives after later IMU samples: its correction computed at its stamp
      # and carried to the present by the error-state transition (transport, Larsen et al. 1998),
      # or the history re-run from its stamp (replay, exact and costlier); one of ['replay',
      # 'transport']
      delayed: "transport"
    vehicle_model:
      # model/velocity output rate (the model runs at the actuator rate) [Hz]; range [0.01, 100.0]
      rate_hz: 1.0
      # an actuator gap longer than this restarts the model [s]; range [0.01, 60.0]
      max_gap_s: 1.0
      # how long (stamp time) an actuator sample waits for the fused state [s]; range [0.0, 60.0]
      wait_s: 2.0
      # start from the fused velocity when its 1σ is below this, else from the model's equilibrium
      # for the actuators [m/s]; range [0.0, inf]
      start_sigma_m_s: 0.1
      # 1σ of the yaw rate output (the fused rate it follows) [rad/s]; range [0.0, inf]
      sigma_r_rad_s: 0.002
    surge_estimator:
      # network file, or a name in share/…/models
      model: "surge_default"
      # 1σ given to the sway and heave outputs of 0 (Assumption 1) [m/s]; range [0.0, inf]
      sigma_sway_heave_m_s: 0.1
      # surge 1σ = this × the network's validation RMS error; range [0.1, 100.0]
      sigma_scale: 1.0
      # a feature outside the training range widened by this fraction of it on each side counts as
      # out of range; range [0.0, 10.0]
      range_margin: 0.1
      # surge 1σ multiplied by this while a window holds a row outside the training range (the
      # network extrapolates there); range [1.0, 1000.0]
      out_of_range_sigma_scale: 10.0
      sampler:
        # an input older than this at a grid time makes the row invalid [s]; range [0.0, 10.0]
        max_age_s: 0.5
        # how long (stamp time) a grid time waits for the slower input [s]; range [0.0, 60.0]
        wait_s: 2.0
    switch:
      # which velocity aiding the filter gets; one of ['dvl', 'model', 'dl', 'auto', 'both',
      # 'none']; live
      mode: "auto"
      # model source in auto and both: the vehicle model or the surge network; one of ['kinetic',
      # 'dl']
      model_source: "kinetic"
      # no good DVL sample for this long: DVL not trusted [s]; range [0.01, inf]; live
      timeout_s: 3.0
      # faster DVL samples are bad [m/s]; range [0.1, inf]; live
      max_speed_m_s: 5.0
      # good DVL samples in a row to trust it again; range [1, inf]; live
      recover_samples: 5
    ros:
      # QoS of every input subscription; one of ['reliable', 'best_effort']; every node
      input_reliability: "reliable"
      # queue depth of every input subscription; range [1, inf]; every node
      input_depth: 1000
      # queue of every (reliable) output; deepen it for a recorder that may fall behind; range [1,
      # inf]; every node
      output_depth: 100
      # nav/current, nav/imu_bias/*, diagnostics [Hz]; range [0.01, 100.0]; every node
      status_rate_hz: 1.0
      # start afresh when sim time, or the stamps of the main input, step back by more than 1 s (a
      # replay restarted); every node
      restart_on_time_jump: true
      # nav/odometry and nav/fix [Hz]; range [0.1, 1000.0]; fusion_node
      odometry_rate_hz: 10.0
      # inputs are applied in publication order this late [s]; range [0.001, 1.0]; fusion_node
      reorder_window_s: 0.02
      # [s]; range [0.01, inf]; fusion_node, ins_node
      imu_timeout_s: 0.5
      # aiding velocities [s]; range [0.01, inf]; fusion_node
      velocity_timeout_s: 5.0
      # [s]; range [0.01, inf]; fusion_node
      depth_timeout_s: 5.0
      # fixes are occasional: none by default [s]; range [0.01, inf]; fusion_node
      fix_timeout_s: ~
      # IMU kept for re-integration [s]; range [0.05, inf]; ins_node
      buffer_s: 2.0
      # older fused state: free-inertial is reported [s]; range [0.01, inf]; ins_node
      fused_timeout_s: 1.0
      # a gap is crossed in steps of its period, as fusion_node does (fusion.imu.rate_hz) [Hz];
      # range [1.0, inf]; ins_node
      imu_rate_hz: 100.0
      # a longer IMU gap drops the state until the next fused one (fusion_node drops its own
      # beyond imu.max_bridge_s) [s]; range [0.01, inf]; ins_node
      max_gap_s: 120.0
      # map -> odom and odom -> base_link on /tf at every IMU sample (needs tf2_msgs: a full ROS
      # install); ins_node
      publish_tf: true
      # diagnostics only [s]; range [0.01, inf]; aiding_switch_node
      dvl_timeout_s: 5.0
      # diagnostics only [s]; range [0.01, inf]; aiding_switch_node
      model_timeout_s: 5.0
      # [s]; range [0.01, inf]; vehicle_model_node, surge_estimator_node
      actuator_timeout_s: 1.0
      # nav/odometry [s]; range [0.01, inf]; vehicle_model_node, surge_estimator_node
      state_timeout_s: 1.0
      # nav/current [s]; range [0.01, inf]; vehicle_model_node
      current_timeout_s: 5.0
