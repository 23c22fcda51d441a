# Mirrors the square manoeuvres of Hegrenaes et al. (2008) Table IV: constant depth, constant
# shaft speed (the paper's 165 rpm HUGIN cruise; REMUS cruise here), repeated 300 m squares,
# a 2 cm/s current towards 305 deg (Table IV square 2: 0.018 m/s at 305.5 deg).
name: square_current
description: repeated squares at constant depth for current estimation (paper Table IV)
duration_s: 2400.0            # s, 40 min
start_time_utc: '2006-10-06T03:01:00Z'
seed: 2
datum: {lat_deg: 59.4833, lon_deg: 10.4667, height_m: 0.0}
path:
  type: square
  heading_deg: 0.0            # deg
  leg_length_m: 300.0         # m
  legs: 4
  repeat: true
schedule:
  - {t_s: 0.0, depth_m: 30.0, speed_m_s: 1.5}
current:
  north_m_s: 0.01147          # m/s: 0.020 m/s towards 305 deg
  east_m_s: -0.01638          # m/s
seabed: {depth_m: 70.0}
sensors:
  imu: {grade: navigation}
  usbl: {ship_m: [150.0, 150.0, 0.0]}
