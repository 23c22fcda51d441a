# A low-cost vehicle (the simulator's lowcost_trials): an AHRS at 2 Hz that logs angular
# rates derived from its attitude, a DVL, USBL, a magnetic compass, in fresh water. What
# `run`, `identify` and `train-surge` need to read its trial logs.

interfaces:
  water_density_kg_m3: 1000.0  # kg/m3, fresh water
  atmosphere_pa: 101325.0      # Pa

fusion:
  imu:
    rate_hz: 2.0               # Hz
    earth_rate: false          # rates derived from the attitude: w.r.t. n, no earth rate
    gap_s: 1.5                 # s: 2-Hz stamps jitter by milliseconds; longer is a gap
    # MEMS AHRS figures (1 sigma)
    gyro_arw_deg_rt_h: 0.4     # deg/sqrt(h)
    accel_vrw_m_s_rt_h: 0.07   # m/s/sqrt(h)
    gyro_bias_deg_h: 10.0      # deg/h
    gyro_bias_tau_s: 600.0     # s
    accel_bias_ug: 50.0        # micro-g
    accel_bias_tau_s: 600.0    # s
  history_s: 30.0              # s: 60 samples at 2 Hz
  dvl:
    mounting: {translation_m: [-0.3, 0.0, -0.08]}
  heading:
    sigma_deg: 1.0             # deg

surge_estimator:
  sampler:
    max_age_s: 1.5             # s: actuators and attitude at 2 Hz, stamps jittered by ms
