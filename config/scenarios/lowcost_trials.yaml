# Short identification runs of a low-cost vehicle in a lake, as such vehicles log them: an
# AHRS at 2 Hz whose angular rates are derived from its attitude (no earth rate), actuators at
# 2 Hz, stamps jittered by milliseconds, a DVL driver that marks unused covariance blocks -1,
# fresh water. Squares of 60 m so that a run of 30-240 s (--duration) has speed steps and turns.
name: lowcost_trials
description: low-cost vehicle trial runs (2 Hz AHRS, derived rates, jittered stamps, lake)
duration_s: 240.0             # s; runs of 30-240 s with --duration
start_time_utc: '2024-06-12T08:00:00Z'
seed: 21
datum: {lat_deg: 61.0800, lon_deg: 10.4300, height_m: 0.0}   # a lake; heights from its surface
water_density_kg_m3: 1000.0   # kg/m3, fresh water
# Trimmed for fresh water and slow flight: 2 N positive (REMUS 100's 7 N would hold depth
# nose-down below 1.2 m/s, outside the 3-DOF model's level flight).
vehicle_overrides: {rigid_body: {buoyancy_n: 301.0}}
path:
  type: square
  heading_deg: 20.0           # deg
  leg_length_m: 60.0          # m
  legs: 4
  repeat: true
  lookahead_m: 8.0
  acceptance_m: 4.0
schedule:
  - {t_s: 0.0, depth_m: 8.0, speed_m_s: 1.0}
  - {t_s: 60.0, speed_m_s: 1.6}
  - {t_s: 120.0, speed_m_s: 0.8, depth_m: 10.0}
  - {t_s: 180.0, speed_m_s: 1.3}
current:
  north_m_s: 0.01
  east_m_s: -0.015
seabed: {depth_m: 30.0}
sensors:
  imu:
    grade: mems
    rate_hz: 2.0              # Hz, the AHRS's logged rate
    rates: derived
    stamp_jitter_s: 0.003     # s, +-
  dvl: {rate_hz: 2.0, noise_m_s: 0.01, not_provided_blocks: true}
  actuators: {rate_hz: 2.0, stamp_jitter_s: 0.003}
  usbl: {ship_m: [30.0, 30.0, 0.0], rate_hz: 0.2}
  compass: {rate_hz: 2.0, heading_sigma_deg: 1.0, heading_bias_deg: 1.0}
  pressure: {rate_hz: 2.0}
  truth: {start_s: 0.5}       # the reference starts after the AHRS, as a logged one does
