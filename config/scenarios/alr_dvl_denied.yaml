# Long-range style mission (001: Autosub Long Range): slow cruise, GPS only at the surface
# (a surface interval at the start and at the end), no USBL, and a long stretch over deep water
# (500 m seabed) where the DVL has no bottom lock (about 30 min mid-mission).
name: alr_dvl_denied
description: slow cruise, GPS at the surface only, DVL out of range for ~30 min
duration_s: 4800.0            # s, 80 min
start_time_utc: '2021-11-16T09:00:00Z'
seed: 4
datum: {lat_deg: 57.2300, lon_deg: -4.5200, height_m: 0.0}
# Trimmed for a slow mission: 2 N positive instead of Prestero's 7 N (set for 1.5 m/s), which
# the fins cannot hold down at 1 m/s.
vehicle_overrides: {rigid_body: {buoyancy_n: 301.0}}
path:
  type: waypoints
  waypoints_m: [[0.0, 0.0], [1500.0, 0.0], [1500.0, 1500.0], [0.0, 1500.0]]   # m
  repeat: true
schedule:
  - {t_s: 0.0, depth_m: 0.2, speed_m_s: 1.0}    # at the surface: GPS
  - {t_s: 240.0, depth_m: 50.0}                 # dive
  - {t_s: 4440.0, depth_m: 0.2}                 # surface again
current:
  north_m_s: -0.03
  east_m_s: 0.04
  amplitude_m_s: 0.01
  period_s: 44700.0
seabed:
  depth_m: 110.0              # m: 60 m altitude at 50 m depth
  regions:
    - {north_m: [1000.0, 2000.0], east_m: [100.0, 1500.0], depth_m: 500.0}
sensors:
  imu: {grade: navigation}
  usbl: {enabled: false}
  dvl: {max_range_m: 80.0}
