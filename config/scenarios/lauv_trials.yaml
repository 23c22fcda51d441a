# The LAUV's identification trial (the simulator's second vehicle, config/vehicles/
# lauv_6dof.yaml): speed_steps' reciprocal tracks and speed and depth steps, flown by the LAUV
# for 40 min, DVL throughout. `identify` fits the navigation's model to it from the owner's
# prior (config/vehicles/lauv.yaml), never from the simulator's coefficients.
base: speed_steps
name: lauv_trials
description: the LAUV's 40-min identification trial (speed_steps flown by the LAUV)
duration_s: 2400.0            # s, 40 min
seed: 21
vehicle: lauv_6dof
autopilot:
  cruise_speed_m_s: 1.5       # m/s: the shaft speed that holds it (thrust = drag)
  cruise_prop_rad_s: 126.0    # rad/s
