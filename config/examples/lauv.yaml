# A LAUV-class AUV (1 m, 18 kg; one thruster, rudder and elevator fins), written from its
# sensor spec sheet alone (the foreign test bag's lauv_sensors.yaml): what its owner gives
# `run --config`, `identify --config` or the nodes' --params-file. Every mounting is a TF
# transform, child in base_link (FLU: x forward, y port, z up), as the sheet and the bag's
# /tf_static state them; units in the key names.

interfaces:
  imu_convention: flu          # REP-145: angular velocity and specific force in imu_link, +g up
  dvl_convention: flu          # twist.linear in dvl_link axes
  compass_convention: enu      # orientation of compass_link in ENU, true north
  output_convention: enu
  water_density_kg_m3: 1025.0  # kg/m3, sea water (the sheet's pressure model)
  atmosphere_pa: 101325.0      # Pa
  gravity_m_s2: 9.80665        # m/s2, as the sheet turns depth into pressure

init:
  position: fix                # the first USBL fix
  heading: compass

fusion:
  imu:
    mounting:                  # imu_link: at the base_link origin, yawed +0.5 deg
      translation_m: [0.0, 0.0, 0.0]
      quaternion_xyzw: [0.0, 0.0, 0.0043633, 0.9999905]
    rate_hz: 50.0              # Hz
    # navigation grade: 1-sigma figures of the sheet, per axis
    gyro_arw_deg_rt_h: 0.003           # deg/sqrt(h)
    accel_vrw_m_s_rt_h: 0.001          # m/s/sqrt(h)
    gyro_bias_initial_deg_h: 0.005     # deg/h, turn-on bias
    gyro_bias_deg_h: 0.0025            # deg/h, Gauss-Markov drift
    gyro_bias_tau_s: 3600.0            # s
    accel_bias_initial_ug: 30.0        # micro-g, turn-on bias
    accel_bias_ug: 15.0                # micro-g, Gauss-Markov drift
    accel_bias_tau_s: 3600.0           # s
  dvl:
    mounting:                  # dvl_link: 0.3 m aft, 0.1 m below, yawed +45 deg (x forward-port)
      translation_m: [-0.3, 0.0, -0.1]
      quaternion_xyzw: [0.0, 0.0, 0.3826834, 0.9238795]
    covariance: max            # the driver's covariance (noise and scale), at least floor_m_s
    sigma_m_s: 0.008           # m/s, a message without a covariance: noise + 0.3 % of 1.5 m/s
    floor_m_s: 0.005           # m/s, the sheet's white noise
  depth:
    mounting: {translation_m: [0.0, 0.0, 0.0]}   # pressure_link at the origin
    sigma_m: 0.02              # m
  fix:
    mounting: {translation_m: [0.0, 0.0, 0.0]}   # usbl_link (transponder) at the origin
    sigma_m: 0.5               # m, a fix without a covariance
  heading:
    mounting: {quaternion_xyzw: [0.0, 0.0, 0.0, 1.0]}   # compass_link aligned with base_link
    sigma_deg: 1.0             # deg
    offset_sigma_deg: 1.0      # deg, the declination is already removed: an unknown residual
