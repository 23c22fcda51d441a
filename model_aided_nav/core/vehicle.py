"""The vehicle: its parameter file, the 3-DOF kinetic model (paper eqs. 5-7), the propeller model.

``config/vehicles/*.yaml`` is read once, into ``VehicleParams`` (the 6-DOF simulator uses all
of it, the navigation model a subset). The kinetic model is eq. (6) in surge, sway and yaw,
Fossen notation, ``ν_r = [u_r, v_r, r]`` water-relative::

    M ν̇_r = τ - c(ν_r) - d(ν_r) ν_r - l(ν_r) - g(Θ)

with ``M = M_RB + M_A``, the rigid-body and added-mass Coriolis, damping and lift all in ν_r
(Prestero's combined coefficients ``Y_ur``, ``N_uv`` … hold added-mass Coriolis and lift
together). For an irrotational current constant in NED this is exact (Fossen 2011, Property
10.1: the body-frame current turns with the vehicle, ``ν̇ - ν̇_r = -ω × v_c^b``, and that
term cancels the current's part of ``C_RB(ν) ν``), so the model needs no current. The paper's
eq. (7) keeps ``C_RB`` in the earth-relative ν with ν̇ ≈ ν̇_r, which it states for low angular
rates or weak currents; in a 15°/s turn in a 0.15 m/s current that leaves a force
``m r u_c`` unbalanced, 10-15 mm/s of sway error on REMUS. Restoring terms from roll and
pitch, propeller thrust with advance-speed dependence and thrust deduction, rudder force
``Y_uudr u_r² δ_r`` and moment ``N_uudr u_r² δ_r``. Heave, roll and pitch are neglected (the
paper's assumption for normal flight). ``KineticModel.step`` integrates it with RK4, open
loop or with the yaw rate taken from the gyro (for directionally unstable hulls).

The propeller model of the DL paper (eq. 15), ``û = k_p sqrt(Σ n|n|)`` over the propellers'
shaft speeds, is ``propeller_surge``.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Dict, NamedTuple, Optional

import numpy as np

from model_aided_nav.core.config import ConfigError, from_mapping, merge, param, read_yaml


@dataclass(frozen=True, kw_only=True)
class RigidBody:
    """Mass properties, origin at the centre of buoyancy (FRD)."""

    mass_kg: float = param(unit='kg', lo=1e-3)
    weight_n: float = param(unit='N', lo=0.0)
    buoyancy_n: float = param(unit='N', lo=0.0)
    cg_m: tuple[float, float, float] = param((0.0, 0.0, 0.0), unit='m')
    inertia_kg_m2: tuple[float, float, float] = param(unit='kg m2', lo=1e-6)
    diameter_m: Optional[float] = param(None, unit='m', lo=1e-3,
                                        doc='hull diameter (the simulator: surface buoyancy)')


MODEL_COEFFICIENTS = (
    'X_udot', 'Y_vdot', 'Y_rdot', 'N_vdot', 'N_rdot', 'X_uu', 'X_u', 'X_vr', 'X_rr', 'Y_vv',
    'Y_rr', 'Y_ur', 'Y_uv', 'Y_uudr', 'N_vv', 'N_rr', 'N_ur', 'N_uv', 'N_uudr')
"""The coefficients of eq. (6) in surge, sway and yaw: all a navigation vehicle file needs."""

HYDRO_COEFFICIENTS = (
    'X_udot', 'Y_vdot', 'Y_rdot', 'Z_wdot', 'Z_qdot', 'K_pdot', 'M_wdot', 'M_qdot', 'N_vdot',
    'N_rdot', 'X_uu', 'X_u', 'Y_vv', 'Z_ww', 'Y_rr', 'Z_qq', 'M_ww', 'M_qq', 'N_vv', 'N_rr',
    'K_pp', 'K_p', 'X_wq', 'X_qq', 'X_vr', 'X_rr', 'Y_wp', 'Y_pq', 'Z_vp', 'Z_rp', 'M_vp', 'M_rp',
    'N_wp', 'N_pq', 'Y_ur', 'Z_uq', 'Y_uv', 'Z_uw', 'M_uw', 'N_uv', 'M_uq', 'N_ur', 'Y_uudr',
    'N_uudr', 'Z_uuds', 'M_uuds')
"""Every coefficient of the 6-DOF model (Prestero 2001), which the simulator's truth needs."""

LINEAR_DAMPING = ('Y_v', 'Y_r', 'N_v', 'N_r', 'Z_w', 'Z_q', 'M_w', 'M_q')
"""Optional linear damping (kg/s, kg m/s, kg m2/s), 0 when absent: Prestero's model has none,
other published models (the LAUV's) do. The navigation model uses the sway and yaw ones if a
vehicle file gives them; ``identify`` fits those a prior names (``LINEAR_TERMS``)."""


@dataclass(frozen=True, kw_only=True)
class Propeller:
    """Thrust ``T = (1 - t) k ω|ω| (1 - J/J0)``, advance ratio ``J = 2π(1-w)u_r/(ωD)``.

    ``t`` is the thrust deduction (the hull's suction on the propeller), ``w`` the wake
    fraction; ``1 - J/J0`` is the linear open-water K_T(J) curve through zero thrust at J0.
    """

    diameter_m: float = param(unit='m', lo=1e-3)
    wake_fraction: float = param(0.0, unit='-', lo=0.0, hi=0.9)
    thrust_deduction: float = param(0.0, unit='-', lo=0.0, hi=0.5)
    zero_thrust_advance_ratio: float = param(unit='-', lo=0.1)
    thrust_coefficient: float = param(unit='N/(rad/s)2', lo=0.0)
    roll_torque_coefficient: float = param(0.0, unit='N m/(rad/s)2')

    @property
    def advance_gain(self):
        """``J/(J0 u_r/ω)`` = 2π(1-w)/(D J0), s/m: thrust falls by this × ω u_r."""
        return 2.0 * math.pi * (1.0 - self.wake_fraction) / (
            self.diameter_m * self.zero_thrust_advance_ratio)

    def thrust(self, omega_p, u_r):
        """Thrust (N) at shaft speed ``omega_p`` (rad/s) and water-relative surge ``u_r``."""
        return (1.0 - self.thrust_deduction) * self.thrust_coefficient * (
            omega_p * abs(omega_p) - self.advance_gain * abs(omega_p) * u_r)


@dataclass(frozen=True, kw_only=True)
class Actuators:
    """Fin and motor limits and first-order lags."""

    fin_limit_rad: float = param(unit='rad', lo=0.0, hi=1.0)
    fin_time_constant_s: float = param(unit='s', lo=1e-3)
    propeller_time_constant_s: float = param(unit='s', lo=1e-3)
    propeller_max_rad_s: float = param(unit='rad/s', lo=0.0)


@dataclass(frozen=True, kw_only=True)
class JointEntry:
    """A JointState mapping for one actuator (see ``msg_adapters.joints``)."""

    joint: str = param()
    field: str = param()
    scale: float = param(1.0)


@dataclass(frozen=True, kw_only=True)
class ModelSpec:
    """How the navigation's 3-DOF model reads the actuators, and how good it is.

    ``propellers`` name the actuators (keys of ``joints``) whose shaft speeds each give the
    ``propeller`` section's thrust; ``rudder`` mixes fin angles into the one effective rudder
    angle of the 3-DOF model (``δ_r = Σ gain · fin``: a cruciform tail is ``{rudder: 1}``, an X
    tail ``{fin_1: 0.25, fin_2: -0.25, …}`` with the signs of its layout). ``identify`` fills
    the rest from data.
    """

    propellers: tuple[str, ...] = param(('propeller',))
    rudder: Dict[str, float] = field(default_factory=lambda: {'rudder': 1.0},
                                     metadata={'doc': 'effective rudder = Σ gain · fin angle'})
    propeller_gain: Optional[float] = param(
        None, unit='m/s per rad/s', lo=0.0, doc='k_p of the propeller model (eq. 15)')
    sigma_m_s: tuple[float, float, float] = param(
        (0.05, 0.05, 0.05), unit='m/s', lo=0.0,
        doc='1σ error of the model output u_r, v_r, w_r = 0 in steady flight, out of '
        "Algorithm 1's manoeuvres (identify: validation error there)")
    manoeuvre_sigma_m_s: Optional[tuple[float, float, float]] = param(
        None, unit='m/s', lo=0.0, doc='1σ error of the model output in the manoeuvres '
        'Algorithm 1 inflates its noise for (identify: validation error there)')
    manoeuvre_tau_s: Optional[tuple[float, float, float]] = param(
        None, unit='s', lo=0.0, doc="correlation time of the model output's error in those "
        "manoeuvres (identify: from the error's increments there over 1 s)")
    propeller_range_rad_s: Optional[tuple[float, float]] = param(
        None, unit='rad/s', doc='shaft speeds the model was identified over')
    rudder_range_rad: Optional[tuple[float, float]] = param(
        None, unit='rad', doc='effective rudder angles the model was identified over')


@dataclass(frozen=True, kw_only=True)
class VehicleParams:
    """A vehicle YAML (``config/vehicles/*.yaml``).

    Navigation needs the mass properties, the ``MODEL_COEFFICIENTS`` of eq. (6), the
    propeller, the joints and the ``model`` section; the 6-DOF simulator also needs the
    other ``HYDRO_COEFFICIENTS``, ``actuators`` and the hull diameter (``complete()``).
    """

    name: str = param()
    rigid_body: RigidBody = param()
    hydrodynamics: Dict[str, float] = param()
    propeller: Propeller = param()
    actuators: Optional[Actuators] = param(None, doc='fin and motor dynamics (the simulator)')
    joints: Dict[str, JointEntry] = param()
    model: ModelSpec = param(ModelSpec())
    identification: Dict[str, Any] = field(
        default_factory=dict, metadata={'doc': 'what identify fitted, its errors and data'})

    def __post_init__(self):
        missing = [c for c in MODEL_COEFFICIENTS if c not in self.hydrodynamics]
        unknown = [c for c in self.hydrodynamics
                   if c not in HYDRO_COEFFICIENTS and c not in LINEAR_DAMPING]
        if missing or unknown:
            raise ValueError(f'hydrodynamics: missing {missing}, unknown {unknown}')
        unmapped = [a for a in (*self.model.propellers, *self.model.rudder)
                    if a not in self.joints]
        if unmapped:
            raise ValueError(f'model: actuators {unmapped} are not in joints')


    def complete(self):
        """Return what a 6-DOF simulation of this vehicle lacks (empty when it has it all)."""
        missing = [f'hydrodynamics.{c}' for c in HYDRO_COEFFICIENTS if c not in self.hydrodynamics]
        if self.actuators is None:
            missing.append('actuators')
        if self.rigid_body.diameter_m is None:
            missing.append('rigid_body.diameter_m')
        return missing


def load_vehicle(path, overrides=None):
    """Load a vehicle YAML, applying a nested mapping of ``overrides`` (validated)."""
    data = read_yaml(path) or {}
    if overrides:
        data = merge(data, overrides)
    if isinstance(data.get('model'), dict) and 'turn_sigma_m_s' in data['model']:
        raise ConfigError(f'{path}: model.turn_sigma_m_s: written by an older identify, whose '
                          'model.sigma_m_s is the error over all flight; run identify again '
                          '(model.sigma_m_s in steady flight, model.manoeuvre_sigma_m_s)')
    try:
        return from_mapping(VehicleParams, data)
    except ConfigError as err:
        raise ConfigError(f'{path}: {err}') from None


class ModelInputError(ValueError):
    """A model input is missing or not finite (the message names which)."""


class Inputs(NamedTuple):
    """What drives the 3-DOF model over a step (floats, or arrays of equal shape).

    ``rudder_rad`` the effective rudder angle (``ModelSpec.rudder``) in the vehicle file's sign
    convention (the yaw moment is ``N_uudr u_r² δ_r``); ``propeller_rad_s`` the shaft speed, or
    a tuple with one per propeller; ``roll_rad`` and ``pitch_rad`` (the restoring terms).
    """

    rudder_rad: float
    propeller_rad_s: Any
    roll_rad: float = 0.0
    pitch_rad: float = 0.0

    def shafts(self):
        """Return the shaft speeds as a tuple."""
        p = self.propeller_rad_s
        return tuple(p) if isinstance(p, (tuple, list)) else (p,)


SURGE, SWAY, YAW = 0, 1, 2
STEP_INPUTS = ('u_r', 'v_r', 'r', 'r_end', 'rudder_rad', 'roll_rad', 'pitch_rad', 'dt')
"""``KineticModel.step``'s inputs as its error names them, before the shaft speeds."""
ALL_ROWS = (True, True, True)
TRANSLATION = (True, True, False)
"""Rows of eq. (6) to integrate: all (open loop), or surge and sway with the yaw rate measured."""


def gravity(inputs):
    """Return ``(sx, sy)``, gravity's direction in body x and y, from the inputs' attitude.

    They are the third row of R_n_b from roll and pitch, held over a step.
    """
    return -np.sin(inputs.pitch_rad), np.sin(inputs.roll_rad) * np.cos(inputs.pitch_rad)


class KineticModel:
    """Eq. (6) in surge, sway, yaw for a ``VehicleParams``; ``nu_r`` is ``(u_r, v_r, r)``.

    Every method takes floats or numpy arrays (one column per case), so identification
    integrates hundreds of data segments in one call with the same equations the vehicle flies.
    The coefficients may be arrays too (``shape``: e.g. (K, 1), one row per parameter set,
    broadcast against the cases): identification's finite-difference Jacobian integrates all
    its perturbed parameter sets in one pass.
    """

    def __init__(self, params, max_step_s=0.05):
        self.params = params
        rb, h = params.rigid_body, params.hydrodynamics
        self.h = h
        self.linear = tuple(h.get(c, 0.0) for c in ('Y_v', 'Y_r', 'N_v', 'N_r'))
        m, xg = rb.mass_kg, rb.cg_m[0]
        self.m, self.xg, self.yg = m, xg, rb.cg_m[1]
        entries = np.broadcast_arrays(
            m - h['X_udot'], 0.0, 0.0,
            0.0, m - h['Y_vdot'], m * xg - h['Y_rdot'],
            0.0, m * xg - h['N_vdot'], rb.inertia_kg_m2[2] - h['N_rdot'])
        self.shape = entries[0].shape
        self.M = np.array(entries, dtype=float).reshape((3, 3) + self.shape)
        self.max_step_s = max_step_s
        self._rows = {}
        self._floats = None  # _surge_sway_floats' function, False for parameter sets

    def forces(self, nu_r, inputs):
        """Right-hand side of eq. (6), ``(X, Y, N)`` (N, N, N m)."""
        return np.array(np.broadcast_arrays(*self._forces(nu_r, inputs, *gravity(inputs))))

    def _forces(self, nu_r, inputs, sx, sy, rows=(SURGE, SWAY, YAW)):
        """Return the ``rows`` of eq. (6)'s right side in order (``sx``, ``sy``: ``gravity``)."""
        h, m, xg, yg = self.h, self.m, self.xg, self.yg
        ur, vr, r = nu_r
        rb = self.params.rigid_body
        W, B = rb.weight_n, rb.buoyancy_n
        out = []
        for row in rows:
            if row == SURGE:
                thrust = sum(self.params.propeller.thrust(w, ur) for w in inputs.shafts())
                out.append((W - B) * sx + h['X_uu'] * ur * abs(ur) + h['X_u'] * ur
                           + h['X_vr'] * vr * r + h['X_rr'] * r * r + thrust
                           + m * (vr * r + xg * r * r))
                continue
            delta = inputs.rudder_rad
            Y_v, Y_r, N_v, N_r = self.linear
            if row == SWAY:
                out.append((W - B) * sy + h['Y_vv'] * vr * abs(vr) + h['Y_rr'] * r * abs(r)
                           + h['Y_ur'] * ur * r + h['Y_uv'] * ur * vr
                           + h['Y_uudr'] * ur * ur * delta + Y_v * vr + Y_r * r
                           + m * (-ur * r + yg * r * r))
            else:
                out.append((xg * W * sy - yg * W * sx) + h['N_vv'] * vr * abs(vr)
                           + h['N_rr'] * r * abs(r) + h['N_ur'] * ur * r + h['N_uv'] * ur * vr
                           + h['N_uudr'] * ur * ur * delta + N_v * vr + N_r * r
                           + m * (-xg * ur * r - yg * vr * r))
        return out

    def _solver(self, free):
        """(free indices, known indices, M_ff⁻¹, M_fk) for a row selection, cached.

        The matrices are nested lists of their entries (floats, or arrays of parameter sets):
        a few products of small arrays cost less than one matrix product's call.
        """
        if free not in self._rows:
            f = [i for i in range(3) if free[i]]
            k = [i for i in range(3) if not free[i]]
            M_ff = np.moveaxis(self.M[np.ix_(f, f)], (0, 1), (-2, -1))
            inv = np.moveaxis(np.linalg.inv(M_ff), (-2, -1), (0, 1))
            fk = self.M[np.ix_(f, k)]

            def entries(m):
                return [[e.item() if e.ndim == 0 else e for e in row] for row in m]
            self._rows[free] = (f, k, entries(inv), entries(fk))
        return self._rows[free]

    def _free_rates(self, nu_r, inputs, free, known_rate, sx, sy):
        """Solve ``M_ff ν̇_f = F_f − M_fk ν̇_k``: the free rows' rates, a list in row order.

        ``known_rate[i]`` is row i's rate (None: all zero).
        """
        f, k, M_inv, M_fk = self._solver(free)
        F = self._forces(nu_r, inputs, sx, sy, f)
        if known_rate is not None:
            for b, j in enumerate(k):
                F = [F[a] - M_fk[a][b] * known_rate[j] for a in range(len(f))]
        if len(f) == 1:
            return [M_inv[0][0] * F[0]]
        return [sum(M_inv[a][b] * F[b] for b in range(len(f))) for a in range(len(f))]

    def derivative(self, nu_r, inputs, free=ALL_ROWS, known_rate=None):
        """``ν̇_r`` (m/s², m/s², rad/s²) of the ``free`` rows; the others' are ``known_rate``.

        With a row's rate known (e.g. ṙ from the gyro), the free rows solve
        ``M_ff ν̇_f = F_f − M_fk ν̇_k``: the measured motion, not the model's, couples in.
        """
        free = tuple(bool(x) for x in free)
        known = None if known_rate is None else [known_rate[i] for i in range(3)]
        rates = iter(self._free_rates(nu_r, inputs, free, known, *gravity(inputs)))
        rows = [next(rates) if free[i] else (0.0 if known is None else known[i])
                for i in range(3)]
        return np.array(np.broadcast_arrays(*rows), dtype=float)

    def integrate(self, nu_r, inputs, dt, free=ALL_ROWS, start=None, end=None):
        """RK4 over ``dt`` s (sub-steps of at most ``max_step_s``), inputs held.

        The ``free`` rows follow eq. (6); the others go linearly from ``start`` to ``end``
        (their measured values at both ends of the step; their rate is the ramp's slope).
        """
        free = tuple(bool(x) for x in free)
        f = [i for i in range(3) if free[i]]
        k = [i for i in range(3) if not free[i]]
        a = {i: nu_r[i] if start is None else start[i] for i in k}
        b = {i: a[i] if end is None else end[i] for i in k}
        slope = {i: (b[i] - a[i]) / dt for i in k}
        sx, sy = gravity(inputs)
        n = max(1, int(math.ceil(dt / self.max_step_s - 1e-9)))
        h = dt / n

        def rate(x, s):
            nu = [None] * 3
            for j, i in enumerate(f):
                nu[i] = x[j]
            for i in k:
                nu[i] = a[i] + slope[i] * s
            return self._free_rates(nu, inputs, free, slope, sx, sy)

        def ahead(x, dx, t):
            return [xj + t * dxj for xj, dxj in zip(x, dx, strict=True)]
        x = [np.asarray(nu_r[i], dtype=float) for i in f]
        for i in range(n):
            s0 = i * h
            k1 = rate(x, s0)
            k2 = rate(ahead(x, k1, 0.5 * h), s0 + 0.5 * h)
            k3 = rate(ahead(x, k2, 0.5 * h), s0 + 0.5 * h)
            k4 = rate(ahead(x, k3, h), s0 + h)
            x = [xj + h / 6.0 * (p + 2.0 * q + 2.0 * r + w)
                 for xj, p, q, r, w in zip(x, k1, k2, k3, k4, strict=True)]
        done = iter(x)
        rows = [next(done) if free[i] else b[i] for i in range(3)]
        return np.array(np.broadcast_arrays(*rows), dtype=float)

    def step(self, nu_r, inputs, dt, r_measured=None):
        """Advance ``nu_r`` by ``dt`` s; raises ``ModelInputError`` for a non-finite input.

        With ``r_measured`` (rad/s: the gyro's yaw rate, a float held over the step or the pair
        at its start and end) the yaw row is not integrated: r follows the measurement and
        only u_r, v_r follow eq. (6). A directionally unstable hull (REMUS 100 is one: it
        needs its heading loop to fly straight) makes an open-loop yaw rate wander off in a
        minute from any small error, and the sway with it; the measured rate keeps the
        translational model honest.
        """
        if r_measured is None:
            r0 = r1 = nu_r[2]
        elif isinstance(r_measured, (tuple, list)):
            r0, r1 = r_measured
        else:
            r0 = r1 = r_measured
        shafts = inputs.shafts()
        values = (nu_r[0], nu_r[1], r0, r1, inputs.rudder_rad, inputs.roll_rad,
                  inputs.pitch_rad, dt, *shafts)
        if not all(map(math.isfinite, values)):
            names = (*STEP_INPUTS, *(f'propeller_rad_s[{i}]' for i in range(len(shafts))))
            bad = [name for name, v in zip(names, values, strict=True) if not math.isfinite(v)]
            raise ModelInputError(f'non-finite model input: {", ".join(bad)}')
        if r_measured is None:
            return self.integrate(nu_r, inputs, dt)
        if all(isinstance(v, float) for v in values) or all(np.ndim(v) == 0 for v in values):
            return self._translation_floats(float(nu_r[0]), float(nu_r[1]), inputs, dt,
                                            float(r0), float(r1))
        return self.integrate((nu_r[0], nu_r[1], r0), inputs, dt, TRANSLATION,
                              (0.0, 0.0, r0), (0.0, 0.0, r1))

    def _translation_floats(self, u, v, inputs, dt, r0, r1):
        """``integrate`` of one case with the yaw rate measured, in floats (the node's path).

        The same RK4 as ``integrate(..., TRANSLATION, ...)`` without numpy's per-call cost
        (a test checks that both agree to 1e-12).
        """
        _, _, ((m00, m01), (m10, m11)), ((c0,), (c1,)) = self._solver(TRANSLATION)
        sx = -math.sin(inputs.pitch_rad)
        sy = math.sin(inputs.roll_rad) * math.cos(inputs.pitch_rad)
        slope = (r1 - r0) / dt
        forces = self._surge_sway_floats()
        if forces is None:  # coefficients of several parameter sets
            def forces(ur, vr, r, shafts, delta, sx, sy):
                return self._forces((ur, vr, r), inputs, sx, sy, (SURGE, SWAY))
        shafts, delta = inputs.shafts(), inputs.rudder_rad

        def rate(u, v, s):
            X, Y = forces(u, v, r0 + slope * s, shafts, delta, sx, sy)
            a0, a1 = X - c0 * slope, Y - c1 * slope
            return m00 * a0 + m01 * a1, m10 * a0 + m11 * a1
        n = max(1, int(math.ceil(dt / self.max_step_s - 1e-9)))
        h = dt / n
        for i in range(n):
            s0 = i * h
            k1 = rate(u, v, s0)
            k2 = rate(u + 0.5 * h * k1[0], v + 0.5 * h * k1[1], s0 + 0.5 * h)
            k3 = rate(u + 0.5 * h * k2[0], v + 0.5 * h * k2[1], s0 + 0.5 * h)
            k4 = rate(u + h * k3[0], v + h * k3[1], s0 + h)
            u = u + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            v = v + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        return np.array([u, v, r1])

    def _surge_sway_floats(self):
        """Return ``_forces``' surge and sway rows as one function of floats, or None.

        ``forces(u_r, v_r, r, shafts, delta, sx, sy) -> (X, Y)``: the same terms in the same
        order (the same floats), with the coefficients looked up once instead of at each of
        the node's 8-16 evaluations per step. None when they are arrays (parameter sets).
        """
        if self._floats is None:
            self._floats = self._build_surge_sway_floats() or False
        return self._floats or None

    def _build_surge_sway_floats(self):
        h, m, xg, yg, rb = self.h, self.m, self.xg, self.yg, self.params.rigid_body
        prop = self.params.propeller
        values = (rb.weight_n - rb.buoyancy_n, h['X_uu'], h['X_u'], h['X_vr'], h['X_rr'],
                  m, xg, yg, h['Y_vv'], h['Y_rr'], h['Y_ur'], h['Y_uv'], h['Y_uudr'],
                  *self.linear[:2], 1.0 - prop.thrust_deduction, prop.thrust_coefficient,
                  prop.advance_gain)
        if any(np.ndim(x) for x in values):
            return None
        (WB, X_uu, X_u, X_vr, X_rr, m, xg, yg, Y_vv, Y_rr, Y_ur, Y_uv, Y_uudr, Y_v, Y_r,
         deduction, k, gain) = (float(x) for x in values)

        def forces(ur, vr, r, shafts, delta, sx, sy):
            thrust = 0
            for w in shafts:
                thrust += deduction * k * (w * abs(w) - gain * abs(w) * ur)
            return (WB * sx + X_uu * ur * abs(ur) + X_u * ur + X_vr * vr * r + X_rr * r * r
                    + thrust + m * (vr * r + xg * r * r),
                    WB * sy + Y_vv * vr * abs(vr) + Y_rr * r * abs(r) + Y_ur * ur * r
                    + Y_uv * ur * vr + Y_uudr * ur * ur * delta + Y_v * vr + Y_r * r
                    + m * (-ur * r + yg * r * r))
        return forces

    def settled(self, nu_r, inputs, r, tolerance_m_s=1e-5, max_s=300.0):
        """``nu_r`` flown on with ``inputs`` held at yaw rate ``r`` until it stops changing.

        The model's own equilibrium for those inputs (at most ``max_s`` s of model time; the
        velocity changes by less than ``tolerance_m_s`` in a second): what to start it from.
        ``steady_surge`` balances thrust against the surge drag alone; REMUS's identified
        model settles 46 mm/s slower and with 5.5 mm/s of sway, which a model started there
        takes 20 s to lose while it is fused as if known to 3 and 0.3 mm/s.
        """
        start = nu = np.asarray(nu_r, dtype=float)
        for _ in range(int(max_s)):
            try:
                new = self.step(nu, inputs, 1.0, r_measured=r)
            except ModelInputError:  # the caller's own step says so
                return start
            if not np.all(np.isfinite(new)):
                return start
            if np.max(np.abs(new[:2] - nu[:2])) < tolerance_m_s:
                return new
            nu = new
        return nu

    def steady_surge(self, propeller_rad_s):
        """Water-relative surge (m/s) at which thrust balances drag in straight, level flight."""
        h = self.h
        shafts = Inputs(0.0, propeller_rad_s).shafts()
        lo, hi = 0.0, 10.0
        for _ in range(80):  # bisection: the net force falls monotonically with speed
            u = 0.5 * (lo + hi)
            net = sum(self.params.propeller.thrust(w, u) for w in shafts) + \
                h['X_uu'] * u * u + h['X_u'] * u
            lo, hi = (u, hi) if net > 0.0 else (lo, u)
        return 0.5 * (lo + hi)


def model_actuators(spec):
    """Return the actuators a ``ModelSpec``'s model reads: its propellers and rudder fins."""
    return (*spec.propellers, *spec.rudder)


def actuator_inputs(spec, values):
    """``(rudder_rad, shaft speeds)`` of an actuator-value mapping through a ``ModelSpec``.

    Raises ``ModelInputError`` naming an actuator the mapping lacks or has non-finite.
    """
    require_actuators(values, model_actuators(spec))
    return effective_rudder(spec, values), tuple(values[a] for a in spec.propellers)


def require_actuators(values, names):
    """Raise ``ModelInputError`` naming the ``names`` that ``values`` lacks or has non-finite."""
    missing = [a for a in names if a not in values]
    if missing:
        raise ModelInputError(f'actuator sample lacks {", ".join(missing)}')
    bad = [a for a in names if not math.isfinite(values[a])]
    if bad:
        raise ModelInputError(f'non-finite actuator value: {", ".join(bad)}')


def effective_rudder(spec, values):
    """Return the 3-DOF rudder angle ``Σ gain · fin`` over ``spec.rudder`` (None if one lacks)."""
    if any(a not in values for a in spec.rudder):
        return None
    return sum(gain * values[a] for a, gain in spec.rudder.items())


def effective_shaft(spec, values):
    """Return the shaft speed ``sign · sqrt(Σ n|n|)`` of ``spec.propellers`` (None if one lacks).

    In rad/s: the speed of a single propeller giving their thrust, for Algorithm 1.
    """
    if any(a not in values for a in spec.propellers):
        return None
    return signed_root(values[a] for a in spec.propellers)


def signed_root(shaft_speeds):
    """``sign · sqrt(Σ n|n|)`` of shaft speeds (rad/s)."""
    total = sum(n * abs(n) for n in shaft_speeds)
    return math.copysign(math.sqrt(abs(total)), total)


def propeller_surge(k_p, shaft_speeds):
    """DL paper eq. (15): ``û = k_p sqrt(Σ n|n|)``, negative when the sum is (astern)."""
    return k_p * signed_root(shaft_speeds)
