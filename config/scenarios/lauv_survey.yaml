# hugin_dropout's lawn-mower survey and 30-min USBL outage (minutes 62-92), flown by the
# simulator's second vehicle, the LAUV (config/vehicles/lauv_6dof.yaml), at its 1.5-m/s cruise.
base: hugin_dropout
name: lauv_survey
description: the LAUV on hugin_dropout's survey, 30-min USBL outage at 62 min
seed: 22
vehicle: lauv_6dof
autopilot:
  cruise_speed_m_s: 1.5       # m/s: the shaft speed that holds it (thrust = drag)
  cruise_prop_rad_s: 126.0    # rad/s
