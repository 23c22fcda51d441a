"""6-DOF torpedo AUV truth dynamics (Prestero 2001), water-relative under an ocean current.

Equations of motion (Prestero eqs. 3.x; Fossen 2011 §10.3 for the current): rigid-body terms in
the earth-relative body velocity ``ν = [u, v, w, p, q, r]``, hydrodynamic terms in the
water-relative ``ν_r = ν - [R_b_n v_c^n; 0]``::

    M_RB ν̇ + C_RB(ν) ν + M_A ν̇_r + C_A(ν_r) ν_r + D(ν_r) ν_r + g(Θ) = τ(ν_r, δ, ω_p)
    ν̇_r = ν̇ - [-ω × v_c^b + R_b_n v̇_c^n; 0]

so ``(M_RB + M_A) ν̇ = F(ν, ν_r, Θ, δ, ω_p) + M_A ν̇_c``. The angular velocity ``[p, q, r]`` is
``ω_nb^b`` (body w.r.t. the local-level NED frame): the hydrodynamics are flat-earth, the
kinematics geodetic (``core.earth``), and ``imu_truth`` adds earth and transport rate, Coriolis
and normal gravity so that a correct strapdown INS reproduces the trajectory.

State vector ``x`` (``STATE`` names the slices): ν (6), lat, lon (rad), h (m, up), q_n_b (4,
xyzw), rudder and stern-plane angle (rad), propeller shaft speed (rad/s).
"""

import math
from types import SimpleNamespace

import numpy as np

from model_aided_nav.core import earth
from model_aided_nav.core.frames import apply_floats, transposed_floats
from model_aided_nav.core.vehicle import (
    HYDRO_COEFFICIENTS, LINEAR_DAMPING, VehicleParams, load_vehicle)

__all__ = ['HYDRO_COEFFICIENTS', 'STATE', 'Remus6Dof', 'VehicleParams', 'imu_truth',
           'load_vehicle', 'rk4_step']


class STATE:
    """Slices of the truth state vector."""

    NU = slice(0, 6)
    V = slice(0, 3)
    W = slice(3, 6)
    LAT, LON, H = 6, 7, 8
    Q = slice(9, 13)
    RUDDER, STERN, PROP = 13, 14, 15
    SIZE = 16


class Remus6Dof:
    """The truth model: ``derivative`` for RK4, ``accelerations`` and ``imu_truth`` for sensors."""

    def __init__(self, params):
        missing = params.complete()
        if missing:
            raise ValueError(f'vehicle {params.name}: a 6-DOF simulation needs {missing}')
        self.params = params
        rb = params.rigid_body
        h = params.hydrodynamics
        self.c = SimpleNamespace(**{**dict.fromkeys(LINEAR_DAMPING, 0.0), **h})
        m = rb.mass_kg
        xg, yg, zg = rb.cg_m
        Ixx, Iyy, Izz = rb.inertia_kg_m2
        M_RB = np.array([
            [m, 0, 0, 0, m * zg, -m * yg],
            [0, m, 0, -m * zg, 0, m * xg],
            [0, 0, m, m * yg, -m * xg, 0],
            [0, -m * zg, m * yg, Ixx, 0, 0],
            [m * zg, 0, -m * xg, 0, Iyy, 0],
            [-m * yg, m * xg, 0, 0, 0, Izz],
        ], dtype=float)
        M_A = -np.array([
            [h['X_udot'], 0, 0, 0, 0, 0],
            [0, h['Y_vdot'], 0, 0, 0, h['Y_rdot']],
            [0, 0, h['Z_wdot'], 0, h['Z_qdot'], 0],
            [0, 0, 0, h['K_pdot'], 0, 0],
            [0, 0, h['M_wdot'], 0, h['M_qdot'], 0],
            [0, h['N_vdot'], 0, 0, 0, h['N_rdot']],
        ], dtype=float)
        self.M_A_lin = M_A[:, :3].copy()
        self.M_inv = np.linalg.inv(M_RB + M_A)
        self.m, self.cg, self.inertia = m, (xg, yg, zg), (Ixx, Iyy, Izz)

    def propeller_thrust(self, omega_p, u_r):
        """Thrust (N) and roll torque (N m) at shaft speed ``omega_p`` (rad/s), surge ``u_r``."""
        p = self.params.propeller
        return p.thrust(omega_p, u_r), p.roll_torque_coefficient * omega_p * abs(omega_p)

    def forces(self, nu, nu_r_lin, R_n_b, rudder, stern, omega_p, depth):
        """Generalized forces except added-mass inertia: ``F`` of the module docstring, (6,).

        Arguments are Python floats and nested lists (``R_n_b`` row-major): this is the
        simulator's inner loop, where numpy scalars would triple its cost. ``depth`` (m, of
        the CB) scales buoyancy by the submerged part of the hull: a positively buoyant vehicle
        floats at the surface instead of rising out of the water.
        """
        c = self.c
        u, v, w, p, q, r = nu
        ur, vr, wr = nu_r_lin
        m = self.m
        xg, yg, zg = self.cg
        Ixx, Iyy, Izz = self.inertia
        rb = self.params.rigid_body
        W = rb.weight_n
        B = rb.buoyancy_n * min(max(0.5 + depth / rb.diameter_m, 0.0), 1.0)
        # Restoring forces from the body-frame gravity direction (third row of R_n_b).
        sx, sy, sz = R_n_b[2]
        thrust, k_prop = self.propeller_thrust(omega_p, ur)
        X = ((W - B) * sx + c.X_uu * ur * abs(ur) + c.X_u * ur + c.X_wq * wr * q
             + c.X_qq * q * q + c.X_vr * vr * r + c.X_rr * r * r + thrust
             + m * (v * r - w * q + xg * (q * q + r * r) - yg * p * q - zg * p * r))
        Y = ((W - B) * sy + c.Y_vv * vr * abs(vr) + c.Y_rr * r * abs(r)
             + c.Y_ur * ur * r + c.Y_wp * wr * p + c.Y_pq * p * q
             + c.Y_uv * ur * vr + c.Y_uudr * ur * ur * rudder + c.Y_v * vr + c.Y_r * r
             + m * (w * p - u * r + yg * (r * r + p * p) - zg * q * r - xg * q * p))
        Z = ((W - B) * sz + c.Z_ww * wr * abs(wr) + c.Z_qq * q * abs(q)
             + c.Z_uq * ur * q + c.Z_vp * vr * p + c.Z_rp * r * p
             + c.Z_uw * ur * wr + c.Z_uuds * ur * ur * stern + c.Z_w * wr + c.Z_q * q
             + m * (u * q - v * p + zg * (p * p + q * q) - xg * r * p - yg * r * q))
        # Moments of the gravity-buoyancy couple (CB at the origin): r_g × (W * g_b).
        K = ((yg * W * sz - zg * W * sy) + c.K_pp * p * abs(p) + c.K_p * p + k_prop
             - (Izz - Iyy) * q * r + m * (yg * (u * q - v * p) + zg * (u * r - w * p)))
        M = ((zg * W * sx - xg * W * sz) + c.M_ww * wr * abs(wr) + c.M_qq * q * abs(q)
             + c.M_uq * ur * q + c.M_vp * vr * p + c.M_rp * r * p
             + c.M_uw * ur * wr + c.M_uuds * ur * ur * stern + c.M_w * wr + c.M_q * q
             - (Ixx - Izz) * r * p + m * (zg * (v * r - w * q) - xg * (u * q - v * p)))
        N = ((xg * W * sy - yg * W * sx) + c.N_vv * vr * abs(vr) + c.N_rr * r * abs(r)
             + c.N_ur * ur * r + c.N_wp * wr * p + c.N_pq * p * q
             + c.N_uv * ur * vr + c.N_uudr * ur * ur * rudder + c.N_v * vr + c.N_r * r
             - (Iyy - Ixx) * p * q + m * (xg * (w * p - u * r) - yg * (v * r - w * q)))
        return np.array([X, Y, Z, K, M, N])

    def accelerations(self, x, R_n_b, v_c_n, dv_c_n):
        """``ν̇`` (6,) for state ``x`` (list), attitude ``R_n_b`` (nested list), current."""
        u, v, w, p, q, r = x[0:6]
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R_n_b
        c0, c1, c2 = v_c_n
        d0, d1, d2 = dv_c_n
        cx, cy, cz = (r00 * c0 + r10 * c1 + r20 * c2, r01 * c0 + r11 * c1 + r21 * c2,
                      r02 * c0 + r12 * c1 + r22 * c2)
        ax, ay, az = (r00 * d0 + r10 * d1 + r20 * d2, r01 * d0 + r11 * d1 + r21 * d2,
                      r02 * d0 + r12 * d1 + r22 * d2)
        # ν̇_c = -ω × v_c^b + R_b_n v̇_c^n
        dnu_c = (ax - (q * cz - r * cy), ay - (r * cx - p * cz), az - (p * cy - q * cx))
        F = self.forces((u, v, w, p, q, r), (u - cx, v - cy, w - cz), R_n_b,
                        x[STATE.RUDDER], x[STATE.STERN], x[STATE.PROP], -x[STATE.H])
        return self.M_inv @ (F + self.M_A_lin @ dnu_c)

    def derivative(self, x, command, current):
        """State derivative for RK4.

        Parameters
        ----------
        x : ndarray (16,)
        command : (rudder_rad, stern_rad, propeller_rad_s)
            Actuator commands, held over the step; limits are applied here.
        current : callable ``(x, v_n) -> (v_c_n, dv_c_n)``
            The current at the vehicle and its time derivative along the path (NED, m/s),
            given the state (a list) and its NED velocity.
        """
        x = x.tolist()
        u, v, w, p, q, r, lat, lon, h, qx, qy, qz, qw, rudder, stern, prop = x
        R = rotation_list(qx, qy, qz, qw)
        v_n = (R[0][0] * u + R[0][1] * v + R[0][2] * w, R[1][0] * u + R[1][1] * v + R[1][2] * w,
               R[2][0] * u + R[2][1] * v + R[2][2] * w)
        v_c_n, dv_c_n = current(x, v_n)
        dnu = self.accelerations(x, R, v_c_n, dv_c_n).tolist()
        a = self.params.actuators
        limit = a.fin_limit_rad
        rudder_c = min(max(command[0], -limit), limit)
        stern_c = min(max(command[1], -limit), limit)
        prop_c = min(max(command[2], 0.0), a.propeller_max_rad_s)
        return np.array(dnu + list(geodetic_rates(lat, h, v_n)) + [
            0.5 * (qw * p + qy * r - qz * q), 0.5 * (qw * q + qz * p - qx * r),
            0.5 * (qw * r + qx * q - qy * p), -0.5 * (qx * p + qy * q + qz * r),
            (rudder_c - rudder) / a.fin_time_constant_s,
            (stern_c - stern) / a.fin_time_constant_s,
            (prop_c - prop) / a.propeller_time_constant_s])


def rotation_list(x, y, z, w):
    """``R_n_b`` (nested lists) of a unit xyzw quaternion, in scalar arithmetic."""
    return [[1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
            [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
            [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)]]


def geodetic_rates(lat, h, v_n):
    """``core.earth.geodetic_rates`` for floats (the simulator's inner loop)."""
    R_N, R_E = earth.radii_of_curvature(lat)
    return v_n[0] / (R_N + h), v_n[1] / ((R_E + h) * math.cos(lat)), -v_n[2]


def imu_truth(x, dnu):
    """Noise-free IMU ``(omega_ib_b, f_ib_b)`` at the body origin for state ``x`` and ``ν̇``.

    ``ω_ib^b = ω_nb^b + R_b_n (ω_ie^n + ω_en^n)`` and
    ``f_ib^b = R_b_n (v̇_eb^n + (2 ω_ie^n + ω_en^n) × v_eb^n - g^n)`` with
    ``v̇_eb^n = R_n_b (ν̇_lin + ω_nb^b × v_b)`` (Groves eqs. 5.44-5.54, inverted), in float
    arithmetic (once per simulator step).
    """
    u, v, w, p, q, r, lat, _, h, qx, qy, qz, qw = x[:13].tolist()
    R = rotation_list(qx, qy, qz, qw)
    v_n = apply_floats(R, (u, v, w))
    R_N, R_E = earth.radii_of_curvature(lat)
    w_ie = (earth.OMEGA_IE * math.cos(lat), 0.0, -earth.OMEGA_IE * math.sin(lat))
    w_en = (v_n[1] / (R_E + h), -v_n[0] / (R_N + h), -v_n[1] * math.tan(lat) / (R_E + h))
    du, dv, dw = dnu[:3].tolist()
    a_b = _cross((p, q, r), (u, v, w))
    dv_n = apply_floats(R, (du + a_b[0], dv + a_b[1], dw + a_b[2]))
    coriolis = _cross(tuple(2.0 * a + b for a, b in zip(w_ie, w_en, strict=True)), v_n)
    g = earth.normal_gravity(lat, h)
    f_n = (dv_n[0] + coriolis[0], dv_n[1] + coriolis[1], dv_n[2] + coriolis[2] - g)
    R_t = transposed_floats(R)
    w_b = apply_floats(R_t, tuple(a + b for a, b in zip(w_ie, w_en, strict=True)))
    return np.array([p + w_b[0], q + w_b[1], r + w_b[2]]), np.array(apply_floats(R_t, f_n))


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rk4_step(f, x, dt, k1=None):
    """One classical RK4 step of ``x' = f(x)``; returns ``(x_next, k1)`` (k1 reusable)."""
    if k1 is None:
        k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), k1
