# Mirrors the DL paper's training mission (001, Sec. 6, Fig. 7-8): reciprocal tracks between
# two waypoints about 530 m apart, with several surge demands so that the data are as varied as
# possible, DVL throughout. Also the identification mission for the kinetic model: the speed
# steps excite surge, the end-of-track turns excite sway and yaw, the depth changes pitch.
# This copy is flown by the vehicle as alr_dvl_denied trims it (2 N positive instead of 7 N): a
# learned surge model is the model of one vehicle as ballasted, so each trim gets its own trial
# mission, as each vehicle does in the DL paper (Sec. 6).
name: speed_steps_alr
description: speed_steps flown by the alr_dvl_denied vehicle trim (2 N positive), DVL throughout
duration_s: 2700.0            # s, 45 min
start_time_utc: '2021-11-15T10:00:00Z'
seed: 5
datum: {lat_deg: 57.2300, lon_deg: -4.5200, height_m: 0.0}   # Loch Ness
path:
  type: reciprocal
  heading_deg: 35.0           # deg
  leg_length_m: 530.0         # m
  legs: 2
  repeat: true
  lookahead_m: 15.0
schedule:
  - {t_s: 0.0, depth_m: 20.0, speed_m_s: 1.0}
  - {t_s: 300.0, speed_m_s: 1.5}
  - {t_s: 600.0, speed_m_s: 0.7, depth_m: 25.0}
  - {t_s: 900.0, speed_m_s: 1.8}
  - {t_s: 1200.0, speed_m_s: 1.2, depth_m: 15.0}
  - {t_s: 1500.0, speed_m_s: 2.0}
  - {t_s: 1800.0, speed_m_s: 0.9, depth_m: 22.0}
  - {t_s: 2100.0, speed_m_s: 1.6}
  - {t_s: 2400.0, speed_m_s: 1.1, depth_m: 18.0}
current:
  north_m_s: 0.02
  east_m_s: 0.01
vehicle_overrides: {rigid_body: {buoyancy_n: 301.0}}   # N, as alr_dvl_denied
seabed: {depth_m: 60.0}
sensors:
  imu: {grade: navigation}
  usbl: {ship_m: [200.0, 150.0, 0.0]}
