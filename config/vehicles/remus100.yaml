# REMUS 100 AUV. Source: T. Prestero, "Verification of a Six-Degree of Freedom Simulation Model
# for the REMUS Autonomous Underwater Vehicle", MSc thesis, MIT/WHOI 2001 (tables A.3, A.4,
# C.2-C.10). Body frame FRD with origin at the centre of buoyancy; SI units; coefficients are
# dimensional (they include rho = 1030 kg/m3). The simulator's 6-DOF truth uses every section;
# the navigation's 3-DOF model is identified from data (model-aided-nav identify).
name: remus100

rigid_body:
  mass_kg: 30.48            # kg, Table A.3 (30.51 in some copies)
  weight_n: 299.0           # N, W = m g
  buoyancy_n: 306.0         # N, B > W: slightly positively buoyant (Table A.3)
  cg_m: [0.0, 0.0, 0.0196]  # m, centre of gravity w.r.t. CB, FRD (x_g, y_g, z_g)
  inertia_kg_m2: [0.177, 3.45, 3.45]  # kg m2, Ixx, Iyy, Izz about the CG axes (Table A.4)
  diameter_m: 0.191         # m, hull diameter (Table A.3)

hydrodynamics:
  # Added mass (Table C.5): kg, kg m/rad, kg m2/rad
  X_udot: -0.930
  Y_vdot: -35.5
  Y_rdot: 1.93
  Z_wdot: -35.5
  Z_qdot: -1.93
  K_pdot: -0.0704
  M_wdot: -1.93
  M_qdot: -4.88
  N_vdot: 1.93
  N_rdot: -4.88
  # Axial, cross-flow and rolling drag (Tables C.2, C.3): kg/m, kg m/rad2, kg m2/rad2
  X_uu: -1.62
  Y_vv: -131.0              # thesis prints -1.31e3; cross-flow integral and Z_ww give -131
  Z_ww: -131.0
  Y_rr: 0.632
  Z_qq: -0.632
  M_ww: 3.18
  M_qq: -188.0
  N_vv: -3.18
  N_rr: -94.0
  K_pp: -0.130
  # Linear skin friction, kg/s: not in the thesis (0 there). Laminar-like drag at low speed that
  # makes steady surge speed not exactly proportional to shaft speed, as on real vehicles.
  X_u: -0.3
  # Linear roll damping from the four fins, kg m2/s: not in the thesis tables (which have only
  # K_pp). Estimated as -4 (rho/2) cLa S_fin u r_f^2 with r_f = 0.1 m at u = 1.5 m/s.
  K_p: -0.6
  # Added-mass cross terms (Tables C.6, C.8): kg/rad, kg m/rad
  X_wq: -35.5
  X_qq: -1.93
  X_vr: 35.5
  X_rr: -1.93
  Y_wp: 35.5
  Y_pq: 1.93
  Z_vp: -35.5
  Z_rp: 1.93
  M_vp: -1.93
  M_rp: 4.86
  N_wp: -1.93
  N_pq: -4.86
  # Combined added mass + body lift + fin lift (eq. 4.48; C.4, C.8, C.10): kg/m, kg/rad, kg m/rad
  Y_ur: 5.22                # Y_ura -0.930 + Y_urf 6.15
  Z_uq: -5.22               # Z_uqa 0.930 + Z_uqf -6.15
  Y_uv: -38.2               # Y_uvl -28.6 + Y_uvf -9.64 (table B.1 prints -28.6, Y_uvl alone)
  Z_uw: -38.2               # Z_uwl -28.6 + Z_uwf -9.64
  M_uw: 24.0                # M_uwa 34.6 + M_uwl -4.47 + M_uwf -6.15
  N_uv: -24.0               # N_uva -34.6 + N_uvl 4.47 + N_uvf 6.15
  M_uq: -2.00               # M_uqa 1.93 + M_uqf -3.93
  N_ur: -2.00               # N_ura 1.93 + N_urf -3.93
  # Fin control (Table C.10): kg/(m rad), kg/rad. Positive rudder turns the nose to port;
  # positive stern plane pitches the nose down.
  Y_uudr: 9.64
  N_uudr: -6.15
  Z_uuds: -9.64
  M_uuds: -6.15

propeller:
  diameter_m: 0.1397        # m, 5.5 in (DTA parameter file)
  wake_fraction: 0.2        # -, advance speed = (1 - w) u_r
  zero_thrust_advance_ratio: 1.0  # -, J at which the linear K_T(J) curve crosses zero
  # Thrust T = k w|w| (1 - J/J0), w in rad/s; k puts the cruise point of Table C.9 (1500 rpm,
  # u = 1.54 m/s) on the thrust = drag balance: T = -X_uu u^2 - X_u u = 4.30 N.
  thrust_coefficient: 2.695e-4      # N/(rad/s)2
  roll_torque_coefficient: -2.2e-5  # N m/(rad/s)2, K_prop = -0.543 N m at 1500 rpm

actuators:
  fin_limit_rad: 0.3491           # rad, +-20 deg
  fin_time_constant_s: 0.1        # s, first-order servo lag
  propeller_time_constant_s: 0.5  # s, first-order motor lag
  propeller_max_rad_s: 162.0      # rad/s, about 1550 rpm

# Joint names in sensor_msgs/JointState (DESIGN §4 defaults); scale maps message to core units.
joints:
  propeller: {joint: propeller, field: velocity, scale: 1.0}  # rad/s, positive ahead
  rudder: {joint: rudder, field: position, scale: 1.0}        # rad
  stern_plane: {joint: stern_plane, field: position, scale: 1.0}  # rad
