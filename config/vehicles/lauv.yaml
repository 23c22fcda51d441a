# LAUV-class AUV (1.08 m, 0.15 m diameter, 18 kg; one thruster, rudder and elevator fins): a
# prior for `model-aided-nav identify`, as the owner of such a vehicle would write it before a
# trial. Weighed and measured: mass, weight, buoyancy, centre of gravity; the yaw inertia of a
# slender body, m L^2 / 12. The 3-DOF hydrodynamic coefficients are REMUS 100's
# (remus100.yaml) scaled to this size by the length ratio 1.08 / 1.33 (added masses by its
# cube, drag and lift per the coefficient's units), with the fins' signs for this vehicle's
# rudder convention: positive rudder turns the nose to starboard (heading increases), so the
# yaw moment N_uudr is positive and the stern's side force Y_uudr negative. Thrust from the
# thruster's datasheet, T = 8.0e-4 n|n| - 0.02 |n| u_r (n in rad/s). Navigation only: the
# 6-DOF simulator needs the full coefficient set (remus100.yaml). FRD, SI, radians.
name: lauv

rigid_body:
  mass_kg: 18.0
  weight_n: 176.58
  buoyancy_n: 177.58
  cg_m: [0.0, 0.0, 0.01]
  inertia_kg_m2: [0.05, 1.78, 1.78]  # Ixx of a 0.15-m cylinder; Iyy = Izz = m L^2 / 12
  diameter_m: 0.15

hydrodynamics:
  X_udot: -0.50
  Y_vdot: -19.0
  Y_rdot: 0.84
  N_vdot: 0.84
  N_rdot: -1.72
  X_uu: -1.07
  X_u: -0.20
  X_vr: 19.0
  X_rr: -0.84
  Y_vv: -86.4
  Y_rr: 0.28
  Y_ur: 2.8
  Y_uv: -25.2
  Y_uudr: -6.36
  N_vv: -1.7
  N_rr: -33.2
  N_ur: -0.87
  N_uv: -12.9
  N_uudr: 3.29

propeller:
  diameter_m: 0.10               # m (datasheet)
  zero_thrust_advance_ratio: 2.513  # J0 = 2 pi / (D * 0.02 / 8.0e-4): the datasheet's u_r term
  thrust_coefficient: 8.0e-4     # N/(rad/s)2

joints:
  propeller: {joint: thruster, field: velocity, scale: 1.0}  # rad/s, positive ahead
  rudder: {joint: fin_rudder, field: position, scale: 1.0}   # rad, positive: nose to starboard
  stern_plane: {joint: fin_elevator, field: position, scale: 1.0}  # rad, positive: nose up
