# Mirrors Hegrenaes, Berglund & Hallingstad (ICRA 2008), Fig. 8: a lawn-mower survey at constant
# depth near 59 29'N 10 28'E (Oslofjord), navigation-grade IMU, USBL fixes at about 1/3 Hz for
# 62 min, none for 30 min (62-92 min), then fixes again. The DVL is in the bag; the comparisons
# drop it on purpose (run --outage / --aiding). REMUS 100 stands in for HUGIN 4500.
name: hugin_dropout
description: lawn-mower survey, 30-min USBL outage at 62 min (paper Fig. 8)
duration_s: 5700.0            # s, 95 min
start_time_utc: '2006-10-06T05:01:09Z'
seed: 1
datum: {lat_deg: 59.4833, lon_deg: 10.4667, height_m: 0.0}
path:
  type: lawnmower
  heading_deg: 0.0            # deg, lines run north-south
  leg_length_m: 900.0         # m
  spacing_m: 100.0            # m
  legs: 8
  repeat: true
schedule:
  - {t_s: 0.0, depth_m: 30.0, speed_m_s: 1.5}   # s, m, m/s
current:
  north_m_s: 0.03             # m/s; 0.039 m/s towards 40 deg
  east_m_s: 0.025             # m/s
  amplitude_m_s: 0.005        # m/s, slow tidal variation
  period_s: 44700.0           # s, M2
seabed: {depth_m: 70.0}       # m: 40 m altitude, inside the DVL's range
sensors:
  imu: {grade: navigation, rate_hz: 100.0}
  dvl: {rate_hz: 1.0}         # Hz, paper Table III
  pressure: {rate_hz: 1.0}    # Hz
  usbl:
    rate_hz: 0.3333           # Hz
    ship_m: [450.0, 350.0, 0.0]   # m, support ship over the middle of the survey
    outages_s: [[3720.0, 5520.0]]  # s, the 30-min dropout
  compass: {rate_hz: 1.0}     # Hz
