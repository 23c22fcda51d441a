# A transit with a tactical-grade IMU (REFERENCE.md preset: 0.5 deg/h, 300 ug) under a rotary
# tidal current (0.15 m/s turning 60 deg/h): GPS at the surface for the first 3 min, then no
# position fix, and the DVL loses bottom lock for about 25 min where the seabed falls away
# (minutes 24-49, on the second leg). What the filter carries into the loss is the current
# the DVL and the model measured together, and how it turns there is not observable.
name: tactical_transit
description: tactical IMU, rotary current, 25 min without bottom lock and without fixes
duration_s: 3600.0            # s, 60 min
start_time_utc: '2024-04-12T08:00:00Z'
seed: 7
datum: {lat_deg: 56.9000, lon_deg: 11.2000, height_m: 0.0}
path:
  type: waypoints
  # 20 min north, then 60 deg to starboard for the rest of the hour
  waypoints_m: [[0.0, 0.0], [1800.0, 0.0], [3600.0, 3117.7]]   # m
  repeat: false
schedule:
  - {t_s: 0.0, depth_m: 0.2, speed_m_s: 1.5}    # at the surface: GPS
  - {t_s: 180.0, depth_m: 40.0}                 # dive
current:
  north_m_s: 0.15             # m/s at the start, then turning clockwise
  rotation_deg_h: 60.0        # deg/h
seabed:
  depth_m: 100.0              # m: 60 m altitude at 40 m depth
  regions:
    # the second leg from about 450 to 2850 m along it: 500 m of water
    - {north_m: [2025.0, 3225.0], east_m: [390.0, 2468.0], depth_m: 500.0}
sensors:
  imu: {grade: tactical, rate_hz: 100.0}
  usbl: {enabled: false}
  dvl: {max_range_m: 80.0}
