# LAUV (Light Autonomous Underwater Vehicle, Porto University): 1.08 m, 0.15 m diameter, 18 kg,
# one thruster, cruciform tail with one rudder and one elevator. The simulator's second truth
# vehicle, from the published model: J. E. da Silva, B. Terra, R. Martins, J. B. de Sousa,
# "Modeling and Simulation of the LAUV Autonomous Underwater Vehicle", MMAR 2007, as the
# foreign LAUV bag's manifest lists it (../shared/foreign/lauv/lauv_train_5min.json). That model
# has linear damping (Y_v, N_r, ...) besides Prestero's quadratic and lift terms; the 3-DOF
# navigation model does not fit those, so identifying this vehicle tests a model structure
# that is not the truth's. Navigation identifies it from its own trial (config/vehicles/
# lauv.yaml is the owner's prior); never give this file to the navigation.
# Body frame FRD, origin at the centre of buoyancy; SI units; dimensional coefficients.
# Sign conventions as on the real vehicle: positive rudder turns the nose to starboard
# (N_uudr > 0), positive elevator pitches the nose up (M_uuds > 0).
name: lauv_6dof

rigid_body:
  mass_kg: 18.0
  weight_n: 176.58          # N, m g
  buoyancy_n: 177.58        # N, 1 N positive
  cg_m: [0.0, 0.0, 0.01]    # m
  # The paper gives the totals with added mass: m_x 19, m_y = m_z 34 kg, I_x 0.04,
  # I_y = I_z 2.1 kg m2. Rigid yaw and pitch inertia: a slender body, m L^2 / 12 = 1.78;
  # roll: 0.035 of the 0.04.
  inertia_kg_m2: [0.035, 1.78, 1.78]
  diameter_m: 0.15

hydrodynamics:
  # Added mass: the paper's totals less the rigid body; no cross terms given (Y_rdot = 0).
  X_udot: -1.0
  Y_vdot: -16.0
  Y_rdot: 0.0
  Z_wdot: -16.0
  Z_qdot: 0.0
  K_pdot: -0.005
  M_wdot: 0.0
  M_qdot: -0.32
  N_vdot: 0.0
  N_rdot: -0.32
  # Linear damping (kg/s, kg m/s, kg m2/s) ...
  X_u: -2.4
  Y_v: -23.0
  Z_w: -23.0
  K_p: -0.3
  M_q: -9.7
  N_r: -9.7
  Y_r: 11.5
  Z_q: -11.5
  M_w: 3.1
  N_v: -3.1
  # ... and quadratic (kg/m, kg m/rad2, kg m2/rad2)
  X_uu: -2.4
  Y_vv: -80.0
  Z_ww: -80.0
  K_pp: -0.0006
  M_qq: -9.1
  N_rr: -9.1
  Y_rr: 0.3
  Z_qq: -0.3
  M_ww: 1.5
  N_vv: -1.5
  # Added-mass Coriolis cross terms, from the added masses as Prestero derives them (eq. 3.x):
  # X_wq = Z_wdot, X_vr = -Y_vdot, Y_wp = -Z_wdot, Z_vp = Y_vdot, M_rp = K_pdot - N_rdot,
  # N_pq = M_qdot - K_pdot; the terms in Y_rdot, Z_qdot (0 here) vanish.
  X_wq: -16.0
  X_qq: 0.0
  X_vr: 16.0
  X_rr: 0.0
  Y_wp: 16.0
  Y_pq: 0.0
  Z_vp: -16.0
  Z_rp: 0.0
  M_vp: 0.0
  M_rp: 0.315
  N_wp: 0.0
  N_pq: -0.315
  # Body and fin lift with the added-mass Munk terms, combined as the paper gives them
  Y_ur: 3.84
  Z_uq: -3.84
  Y_uv: -20.6
  Z_uw: -20.6
  M_uw: -6.0
  N_uv: 6.0
  M_uq: -1.53
  N_ur: -1.53
  # Fins: the paper's F_fin = 9.6 kg/(m rad) force and M_fin = 3.84 kg/rad moment per u^2 delta
  Y_uudr: -9.6
  N_uudr: 3.84
  Z_uuds: 9.6
  M_uuds: 3.84

propeller:
  # T = 8.0e-4 n|n| - 0.02 |n| u_r (n in rad/s): J0 = 2 pi 8.0e-4 / (0.02 D), no wake.
  diameter_m: 0.10
  zero_thrust_advance_ratio: 2.513
  thrust_coefficient: 8.0e-4
  roll_torque_coefficient: 3.0e-6   # N m/(rad/s)2

actuators:
  fin_limit_rad: 0.4363           # rad, +-25 deg
  fin_time_constant_s: 0.1
  propeller_time_constant_s: 0.4
  propeller_max_rad_s: 209.4      # rad/s, 2000 rpm

joints:
  propeller: {joint: thruster, field: velocity, scale: 1.0}
  rudder: {joint: fin_rudder, field: position, scale: 1.0}
  stern_plane: {joint: fin_elevator, field: position, scale: 1.0}
