"""Identification of the 3-DOF model and the propeller model from a trial mission.

Data: per bag, a ``Series`` on the actuator grid: the reference water-relative velocity and yaw
rate (truth in simulation, the DVL-aided navigation minus its current estimate otherwise),
roll, pitch, the effective rudder angle and the shaft speeds.

Fit (output error, one row of eq. 6 at a time): the data are cut into segments of
``segment_s``; in each, the row's state is simulated from the measured value at the segment
start with the same ``KineticModel.integrate`` the vehicle flies, the other two rows following
their measurements, and the parameters minimise the simulated-minus-measured velocity over all
segments (``scipy.optimize.least_squares``). Rows separate because the other rows are measured:
surge (added mass, quadratic and linear drag, thrust coefficient, advance ratio), sway and yaw
(added mass/inertia, cross-flow damping, lift, rudder). A weak prior (1σ = 100 % of the prior
file's value) keeps a parameter the data do not determine at its prior instead of letting it
wander, and its standard error then says so; a row whose excitation is absent (no turns, one
speed) is not fitted at all and a warning says why. Standard errors come from the Jacobian,
inflated by the residuals' correlation time (segment residuals are not independent samples).

Physics bounds every fitted parameter (``physical_bounds``, SNAME signs as in Fossen 2021): added
masses are positive (``X_udot``, ``Y_vdot``, ``N_rdot`` <= 0) and no larger than slender-body
theory allows for a body of this displacement; damping is dissipative (``X_uu``, ``X_u``,
``Y_vv``, ``N_rr`` <= 0) and hull and fin lift oppose sway (``Y_uv`` <= 0); the fins' force and
moment keep the signs the prior gives them for the vehicle's rudder convention; thrust is
positive. The fit is bounded least squares; a parameter that ends on its bound is reported as not
identified, with a warning: the data pull it where no vehicle can be, which says the model's
structure, the reference or the excitation is wrong for that term. The combined coefficients
``Y_ur``, ``N_uv`` and ``N_ur`` (added-mass Coriolis plus lift, of either sign with the fins'
size) are not bounded.

Parameters kept at their priors, and why: mass, inertia, weight, buoyancy and centre of gravity
(weighed and measured on land); thrust deduction and wake fraction (only the products the
thrust coefficient and advance ratio carry are observable from speed alone); X_vr, X_rr, Y_rr,
Y_rdot, N_vdot, N_vv (second-order in sway or yaw rate, or coupling added masses one to two
orders smaller than the terms fitted: their effect on velocity is below the data's noise).
"""

from dataclasses import dataclass, replace
import math

import numpy as np

from model_aided_nav.core.fusion_config import ModelAiding
from model_aided_nav.core.noise_level import manoeuvring
from model_aided_nav.core.vehicle import (Inputs, KineticModel, LINEAR_DAMPING, Propeller,
                                          SURGE, SWAY, TRANSLATION, YAW)

ROWS = {
    'surge': (SURGE, ('X_udot', 'X_uu', 'X_u', 'propeller.thrust_coefficient',
                      'propeller.zero_thrust_advance_ratio')),
    'sway': (SWAY, ('Y_vdot', 'Y_vv', 'Y_uv', 'Y_ur', 'Y_uudr')),
    'yaw': (YAW, ('N_rdot', 'N_uv', 'N_ur', 'N_uudr', 'N_rr')),
}
ADDED_MASS = {'X_udot': 'mass', 'Y_vdot': 'mass', 'N_rdot': 'inertia'}
PRIOR_SIGMA = 1.0       # prior 1σ, as a fraction of the prior value
IDENTIFIED_BELOW = 0.3  # standard error (fraction of the scale) under which data determined it
MIN_TURN_RATE = math.radians(2.0)   # rad/s: no turn faster than this -> no sway/yaw fit
MIN_SPEED_SPREAD = 0.1  # m/s: surge std below this -> one speed, surge terms not separable
MAX_ANGLE_OF_ATTACK_DEG = 8.0  # deg: the 3-DOF model neglects heave; beyond this it is not
MIN_SURGE_M_S = 0.3     # m/s: below this the vehicle is not in flight (hydrodynamic forces ~ u²)
HOLD_OUT_BLOCKS = (2.0, 5.0)  # held-out blocks last 2 to 5 segments (shorter on short trials)
GRAVITY_M_S2 = 9.81     # m/s²: the displaced mass from the buoyancy
DIFF_STEP = 1e-4        # finite-difference step of the fit's Jacobian (relative, as scipy's)
LINEAR_TERMS = {'surge': (), 'sway': ('Y_v', 'Y_r'), 'yaw': ('N_v', 'N_r')}
"""Linear damping, fitted in its row when the prior names it (0 asks for it, with no prior
weight), for a hull whose published model carries it: without it the fit makes up for it with
the fin's side force. REMUS's model has none; no shipped prior names it (on the simulated
LAUV it mended a short trial's run and not the long one's: docs/experiments.md)."""
_LINEAR_FITTED = frozenset(n for names in LINEAR_TERMS.values() for n in names)
assert _LINEAR_FITTED <= set(LINEAR_DAMPING)  # the vehicle model's terms
DISSIPATIVE = ('X_uu', 'X_u', 'Y_vv', 'N_rr', 'Y_uv', 'Y_v', 'N_r')
FIN_TERMS = ('Y_uudr', 'N_uudr')


class IdentificationError(ValueError):
    """The data cannot identify the model (the message says what is missing)."""


@dataclass
class Series:
    """One bag's data on a uniform grid of ``dt`` s; ``valid`` marks samples with every input.

    ``nu_r`` (N, 3) reference ``[u_r, v_r, r]``; ``w_r`` (N,) reference heave through the
    water (its spread is the model's heave error); ``shafts`` (N, P) shaft speeds (rad/s).
    """

    source: str
    t: np.ndarray
    dt: float
    valid: np.ndarray
    nu_r: np.ndarray
    w_r: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    rudder: np.ndarray
    shafts: np.ndarray


@dataclass
class Batch:
    """Equal-length segments side by side: arrays (steps, …, S)."""

    dt: float
    nu_r: np.ndarray      # (L+1, 3, S)
    rudder: np.ndarray    # (L, S)
    shafts: np.ndarray    # (L, P, S)
    roll: np.ndarray      # (L, S)
    pitch: np.ndarray     # (L, S)

    @property
    def size(self):
        """Number of segments."""
        return self.nu_r.shape[2]

    def inputs(self, k):
        """Return the ``Inputs`` held over step k (arrays over segments)."""
        return Inputs(self.rudder[k], tuple(self.shafts[k]), self.roll[k], self.pitch[k])


def in_flight(series, max_angle_of_attack_deg=MAX_ANGLE_OF_ATTACK_DEG,
              min_surge_m_s=MIN_SURGE_M_S):
    """Restrict the series to normal flight (the paper's 3-DOF assumption), and counts.

    Samples with the angle of attack ``atan2(|w_r|, u_r)`` above the limit (the vehicle
    holding depth on hull lift at low speed, steep depth changes) or surge below
    ``min_surge_m_s`` become invalid: there heave and pitch dynamics the model leaves out
    dominate, and fitting them would bend every coefficient.
    """
    out, counts = [], {'samples': 0, 'angle_of_attack': 0, 'slow': 0}
    for s in series:
        aoa = np.degrees(np.arctan2(np.abs(s.w_r), np.abs(s.nu_r[:, 0])))
        steep = s.valid & (aoa > max_angle_of_attack_deg)
        slow = s.valid & ~steep & (s.nu_r[:, 0] < min_surge_m_s)
        counts['samples'] += int(np.sum(s.valid))
        counts['angle_of_attack'] += int(np.sum(steep))
        counts['slow'] += int(np.sum(slow))
        out.append(replace(s, valid=s.valid & ~steep & ~slow))
    return out, counts


def runs(valid):
    """``(start, stop)`` index pairs of the runs of True in ``valid``."""
    edges = np.diff(np.concatenate([[0], valid.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def batch(series, length_s):
    """Cut every valid run of every ``Series`` into segments of ``length_s`` (a ``Batch``)."""
    dts = {round(s.dt, 9) for s in series}
    if len(dts) != 1:
        raise IdentificationError(f'bags have different actuator rates: dt {sorted(dts)} s')
    dt = series[0].dt
    L = max(2, int(round(length_s / dt)))
    cuts = [(s, i) for s in series for a, b in runs(s.valid) for i in range(a, b - L, L)]
    if not cuts:
        raise IdentificationError(f'no stretch of {L * dt:.0f} s with every input in the data')

    def stack(name, n):
        return np.stack([getattr(s, name)[i:i + n] for s, i in cuts], axis=-1)
    return Batch(dt=dt, nu_r=stack('nu_r', L + 1), rudder=stack('rudder', L),
                 shafts=stack('shafts', L), roll=stack('roll', L),
                 pitch=stack('pitch', L))


def whole_runs(series):
    """``(start, stop, Batch)`` of each valid run of one series, as a one-segment batch."""
    out = []
    for a, b in runs(series.valid):
        if b - a < 3:
            continue
        one = replace(series, valid=np.zeros_like(series.valid))
        one.valid[a:b] = True
        out.append((a, b, batch([one], (b - a - 1) * series.dt)))
    return out


def simulate(model, data, free):
    """Integrate the ``free`` rows over every segment; the others follow the data.

    Returns (L+1, 3, S), or (L+1, 3, K, S) for a model whose coefficients are K sets
    (``KineticModel.shape`` (K, 1)).
    """
    x = data.nu_r[0]
    cases = np.broadcast_shapes(model.shape, x.shape[1:])
    x = np.broadcast_to(x.reshape((3,) + (1,) * (len(cases) - 1) + x.shape[1:]), (3,) + cases)
    out = [x]
    with np.errstate(over='ignore', invalid='ignore'):  # a trial step may diverge: see fit_row
        for k in range(data.nu_r.shape[0] - 1):
            x = model.integrate(x, data.inputs(k), data.dt, free, data.nu_r[k],
                                data.nu_r[k + 1])
            out.append(x)
    return np.stack(out)


def with_values(params, values):
    """``params`` with named coefficients replaced (``propeller.<field>`` or hydrodynamics).

    A value is a float, or an array of parameter sets (see ``simulate``).
    """
    hydro = dict(params.hydrodynamics)
    propeller = {}
    for name, value in values.items():
        value = float(value) if np.ndim(value) == 0 else np.asarray(value, dtype=float)
        if name.startswith('propeller.'):
            propeller[name.split('.', 1)[1]] = value
        else:
            hydro[name] = value
    return replace(params, hydrodynamics=hydro,
                   propeller=replace(params.propeller, **propeller))


def value_of(params, name):
    """Return a coefficient's value by the names of ``ROWS``."""
    if name.startswith('propeller.'):
        return getattr(params.propeller, name.split('.', 1)[1])
    return params.hydrodynamics[name]


def scale_of(params, name):
    """Return a parameter's step unit: its prior, or a floor for small added masses."""
    prior = abs(value_of(params, name))
    kind = ADDED_MASS.get(name)
    if kind == 'mass':
        return max(prior, 0.05 * params.rigid_body.mass_kg)
    if kind == 'inertia':
        return max(prior, 0.05 * params.rigid_body.inertia_kg_m2[2])
    return prior if prior > 0.0 else 1.0


def physical_bounds(params, name):
    """``(lo, hi, why)``: the values a fitted parameter can take on a real vehicle.

    Added mass (SNAME: ``M_A = -diag(X_udot, Y_vdot, N_rdot)`` >= 0) is bounded by slender-body
    theory from the displaced water ``m_d = B / g``: a body of revolution elongated along x
    has a surge added mass below a sphere's ``m_d / 2``; its sway added mass is about ``m_d``
    (the strip theory of a cylinder) and its added yaw inertia about the displaced water's,
    ``I_z m_d / m`` — twice that allows for fins.
    """
    rb = params.rigid_body
    displaced = rb.buoyancy_n / GRAVITY_M_S2 if rb.buoyancy_n > 0.0 else rb.mass_kg
    if name == 'X_udot':
        return -0.5 * displaced, 0.0, 'surge added mass within [0, half the displaced mass]'
    if name == 'Y_vdot':
        return -2.0 * displaced, 0.0, 'sway added mass within [0, twice the displaced mass]'
    if name == 'N_rdot':
        return (-2.0 * rb.inertia_kg_m2[2] * displaced / rb.mass_kg, 0.0,
                "added yaw inertia within [0, twice the displaced water's]")
    if name in DISSIPATIVE:
        return -math.inf, 0.0, ('lift opposes sway' if name == 'Y_uv' else
                                'damping is dissipative')
    if name in FIN_TERMS:
        prior = value_of(params, name)
        why = 'the fin keeps the sign its rudder convention gives it in the prior'
        if prior > 0.0:
            return 0.0, math.inf, why
        if prior < 0.0:
            return -math.inf, 0.0, why
    if name.startswith('propeller.'):
        meta = Propeller.__dataclass_fields__[name.split('.', 1)[1]].metadata
        lo = -math.inf if meta['lo'] is None else meta['lo']
        hi = math.inf if meta['hi'] is None else meta['hi']
        return lo, hi, "the vehicle file's range"
    return -math.inf, math.inf, 'not bounded'


def row_names(params, row):
    """Return the coefficients fitted in ``row``: ``ROWS``' and the ``LINEAR_TERMS`` named."""
    return ROWS[row][1] + tuple(n for n in LINEAR_TERMS[row] if n in params.hydrodynamics)


def unweighted(params, name):
    """Whether ``name``'s prior carries no weight: a linear term the prior names at 0."""
    return name in _LINEAR_FITTED and value_of(params, name) == 0.0


def check_prior(params, rows):
    """``IdentificationError`` naming a prior value outside its physical bounds."""
    bad = []
    for row in rows:
        for name in row_names(params, row):
            lo, hi, why = physical_bounds(params, name)
            value = value_of(params, name)
            if not lo <= value <= hi:
                bad.append(f'{name} = {value:g} outside [{lo:g}, {hi:g}] ({why})')
    if bad:
        raise IdentificationError('the prior vehicle file is not physical: ' + '; '.join(bad))
    y, n = (value_of(params, name) for name in FIN_TERMS)
    if y * n > 0.0:
        return [f"the prior's rudder force Y_uudr ({y:g}) and moment N_uudr ({n:g}) have the "
                'same sign: that is a fin ahead of the centre; stern fins give opposite signs']
    return []


def correlation_time(residuals):
    """Integrated autocorrelation time (in samples) of residuals (L, S), at least 1."""
    r = residuals - residuals.mean(axis=0)
    var = float(np.mean(r * r))
    if var == 0.0:
        return 1.0
    tau = 1.0
    for lag in range(1, r.shape[0] // 2):
        rho = float(np.mean(r[lag:] * r[:-lag])) / var
        if rho < 0.05:
            break
        tau += 2.0 * rho
    return tau


def excitation(span):
    """Warnings about rows the data cannot identify, from ``excitation_of``: ``{row: reason}``."""
    out = {}
    if span['surge_std_m_s'] < MIN_SPEED_SPREAD:
        out['surge'] = (f'surge speed hardly varies (std {span["surge_std_m_s"]:.3f} m/s < '
                        f'{MIN_SPEED_SPREAD}): fly several speeds to separate drag from thrust')
    turn = span['max_turn_rate_deg_s']
    if turn < math.degrees(MIN_TURN_RATE):
        reason = (f'no turns (max |r| {turn:.2f} deg/s < '
                  f'{math.degrees(MIN_TURN_RATE):.0f}): sway and yaw terms are unidentifiable')
        out['sway'] = out['yaw'] = reason
    return out


@dataclass
class RowFit:
    """One row's fit, and the final residuals (steps, segments).

    Per parameter: its value, standard error (also as a fraction of its scale), ``on_bound``
    ('lower', 'upper' or None) and its correlations with the row's others.
    """

    values: np.ndarray
    std_errors: np.ndarray
    relative: np.ndarray
    on_bound: list
    correlation: np.ndarray
    residuals: np.ndarray


def fit_row(prior, data, row, names, free, max_nfev=60):
    """Fit one row's ``names`` by least squares within their ``physical_bounds`` (``RowFit``)."""
    from scipy.optimize import least_squares  # the vehicle side never needs scipy.optimize

    index = ROWS[row][0]
    base = np.array([value_of(prior, n) for n in names])
    scale = np.array([scale_of(prior, n) for n in names])
    bounds = np.array([physical_bounds(prior, n)[:2] for n in names])
    lo, hi = (bounds[:, 0] - base) / scale, (bounds[:, 1] - base) / scale
    weight = np.array([0.0 if unweighted(prior, n) else 1.0 / PRIOR_SIGMA for n in names])

    def residuals_of(thetas):
        """Residuals of K parameter sets (K, P) in one integration: (K, L, S)."""
        values = base + scale * thetas
        params = with_values(prior, {n: values[:, j, None] for j, n in enumerate(names)})
        sim = simulate(KineticModel(params), data, free)[1:, index]  # (L, K, S)
        e = np.moveaxis(sim, 1, 0) - data.nu_r[1:, index]
        # A diverging trial (an unstable parameter set) costs as much as a 10 m/s error.
        return np.nan_to_num(e, nan=10.0, posinf=10.0, neginf=-10.0).clip(-10.0, 10.0)

    # The residual and its forward-difference neighbours (scipy's '2-point' with ``diff_step``)
    # in one integration: it costs its steps' numpy calls, hardly the number of parameter sets,
    # and scipy asks for the Jacobian at each point it accepts, right after the residual there.
    last = {}
    inward = [False]  # the solver's: step inwards where a forward step leaves the bounds

    def evaluated(theta):
        key = (theta.tobytes(), inward[0])
        if key not in last:
            last.clear()
            h = DIFF_STEP * np.where(theta >= 0.0, 1.0, -1.0) * np.maximum(1.0, np.abs(theta))
            if inward[0]:
                h = np.where((theta + h > hi) | (theta + h < lo), -h, h)
            h = (theta + h) - theta
            e = residuals_of(np.vstack([theta, theta + np.diag(h)]))
            last[key] = e[0], (e[1:] - e[0]).reshape(len(h), -1).T / h
        return last[key]

    def residual_of(theta):
        return evaluated(theta)[0]

    def solve(objective, jacobian, theta, bounded):
        # Unbounded first: bounded solvers step short near a bound even when the optimum is
        # far from it (TRF took 3× the evaluations on REMUS); the bounds then only decide an
        # unphysical fit, with dogbox (active set: converged where TRF ran out of evaluations).
        if not bounded:
            inward[0] = False
            result = least_squares(objective, theta, jac=jacobian, method='trf', x_scale=1.0,
                                   max_nfev=max_nfev)
            if np.all((result.x >= lo) & (result.x <= hi)):
                return result, False
        inward[0] = True
        return least_squares(objective, np.clip(theta if bounded else result.x, lo, hi),
                             jac=jacobian, method='dogbox', x_scale=1.0, bounds=(lo, hi),
                             max_nfev=max_nfev), True

    e0 = residual_of(np.zeros(len(names)))
    sigma = max(float(np.sqrt(np.mean(e0 * e0))), 1e-6)
    correlated = 1.0
    theta, bounded = np.zeros(len(names)), False
    for _ in range(2):  # the second pass weights the prior with the first pass's residuals
        def objective(th, noise=sigma * correlated):
            return np.concatenate([residual_of(th).ravel() / noise, th * weight])

        def jacobian(th, noise=sigma * correlated):
            return np.vstack([evaluated(th)[1] / noise, np.diag(weight)])
        result, bounded = solve(objective, jacobian, theta, bounded)
        theta = result.x
        e = residual_of(theta)
        sigma = max(float(np.sqrt(np.mean(e * e))), 1e-9)
        correlated = math.sqrt(correlation_time(e))
    J = result.jac
    cov = np.linalg.pinv(J.T @ J)
    se_theta = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(divide='ignore', invalid='ignore'):
        corr = np.nan_to_num(cov / np.outer(se_theta, se_theta))
    on_bound = [{-1: 'lower', 1: 'upper'}.get(int(a)) for a in result.active_mask]
    return RowFit(base + scale * theta, scale * se_theta, se_theta, on_bound, corr, e)


def excitation_of(series):
    """Return what the data span (speeds, turn rates, rudder): what they can identify."""
    valid = np.concatenate([s.valid for s in series])
    nu = np.concatenate([s.nu_r for s in series])[valid]
    rudder = np.concatenate([s.rudder for s in series])[valid]
    return {'surge_m_s': [float(nu[:, 0].min()), float(nu[:, 0].max())],
            'surge_std_m_s': float(np.std(nu[:, 0])),
            'max_turn_rate_deg_s': float(np.degrees(np.max(np.abs(nu[:, 2])))),
            'turning_fraction': float(np.mean(np.abs(nu[:, 2]) >= MIN_TURN_RATE)),
            'rudder_deg': [float(np.degrees(rudder.min())), float(np.degrees(rudder.max()))]}


def identify(prior, series, segment_s=20.0, rows=tuple(ROWS), progress=None):
    """Fit ``prior`` (``VehicleParams``) to ``series``; returns ``(params, report dict)``."""
    if not series:
        raise IdentificationError('no data')
    prior_warnings = check_prior(prior, rows)
    series, excluded = in_flight(series)
    try:
        data = batch(series, segment_s)
    except IdentificationError as err:
        raise IdentificationError(
            f'{err} (of {excluded["samples"]} samples, {excluded["angle_of_attack"]} are above '
            f'the {MAX_ANGLE_OF_ATTACK_DEG:.0f}° angle-of-attack limit and {excluded["slow"]} '
            f'slower than {MIN_SURGE_M_S} m/s: the 3-DOF model needs level flight)') from None
    span = excitation_of(series)
    skip = excitation(span)
    params = prior
    report = {'parameters': {}, 'residuals': {}, 'warnings': prior_warnings,
              'excluded': excluded, 'excitation': span,
              'segments': {'count': data.size, 'length_s': (data.nu_r.shape[0] - 1) * data.dt}}
    for i, row in enumerate(rows):
        index, names = ROWS[row][0], row_names(prior, row)
        if row in skip:
            report['warnings'].append(f'{row}: not fitted, kept at priors: {skip[row]}')
            continue
        free = tuple(j == index for j in range(3))
        fit = fit_row(params, data, row, names, free)
        params = with_values(params, dict(zip(names, fit.values, strict=True)))
        for k, name in enumerate(names):
            lo, hi, why = physical_bounds(prior, name)
            rel, bound = float(fit.relative[k]), fit.on_bound[k]
            no_prior = unweighted(prior, name)
            if no_prior:  # no prior to be a fraction of: the value's
                rel = float(fit.std_errors[k] / max(abs(fit.values[k]), 1e-12))
            identified = bool(rel < IDENTIFIED_BELOW) and bound is None
            others = {names[j]: round(float(fit.correlation[k, j]), 3)
                      for j in range(len(names)) if j != k and abs(fit.correlation[k, j]) > 0.9}
            report['parameters'][name] = {
                'prior': float(value_of(prior, name)), 'value': float(fit.values[k]),
                'std_error': float(fit.std_errors[k]), 'relative_std_error': rel,
                'identified': identified, 'bounds': [lo, hi], 'on_bound': bound,
                'correlated_with': others}
            if bound is not None:
                report['warnings'].append(
                    f'{name}: ended on its {bound} physical bound '
                    f'{lo if bound == "lower" else hi:g} ({why}): the data pull it where no '
                    'vehicle can be; the model, the reference or the excitation is wrong for '
                    'this term')
            elif not identified:
                report['warnings'].append(
                    f'{name}: weakly determined by the data (standard error '
                    f'{fit.std_errors[k]:.3g}, {100 * rel:.0f} % of its '
                    + ('value)' if no_prior else 'prior); the fit leans on the prior'))
        e = fit.residuals
        report['residuals'][row] = {'rms': float(np.sqrt(np.mean(e * e))),
                                    'mae': float(np.mean(np.abs(e)))}
        if progress is not None:
            progress((i + 1) / len(rows))
    return params, report


def hold_out(series, fraction, segment_s):
    """Split each series in time into fit and held-out samples: ``(fit, held, block_s)``.

    Every ``round(1 / fraction)``-th block of each bag's flight is held out, so that the
    held-out data cover the whole trial (its speeds and turns) rather than its last minutes.
    Blocks last 5 segments, or less on a short bag (at least 2 segments, so that each
    held-out block has an open-loop yaw window). ``fraction`` 0 holds nothing out.
    ``block_s`` lists each series' block length; ``held`` leaves out series with none held.
    """
    if fraction <= 0.0:
        return series, [], []
    if not fraction < 1.0:
        raise IdentificationError(f'the held-out fraction must be below 1, got {fraction}')
    n = max(2, int(round(1.0 / fraction)))
    fit, held, blocks = [], [], []
    for s in series:
        span = float(s.t[s.valid][-1] - s.t[s.valid][0]) if np.any(s.valid) else 0.0
        block = max(HOLD_OUT_BLOCKS[0] * segment_s,
                    min(HOLD_OUT_BLOCKS[1] * segment_s, span / (2 * n)))
        blocks.append(block)
        k = np.floor((s.t - s.t[0]) / block).astype(int)
        out = (k % n) == n - 1
        fit.append(replace(s, valid=s.valid & ~out))
        held.append(replace(s, valid=s.valid & out))
    return fit, [h for h in held if np.any(h.valid)], blocks


def propeller_gain(series):
    """Least-squares ``k_p`` of eq. (15) over the samples in flight: ``(k_p, std_error)``."""
    series, _ = in_flight(series)
    s = np.concatenate([np.sqrt(np.abs(np.sum(x.shafts * np.abs(x.shafts), axis=1)))[x.valid]
                        for x in series])
    u = np.concatenate([x.nu_r[x.valid, 0] for x in series])
    if not np.any(s > 0.0):
        raise IdentificationError('the propeller never turns in the data')
    k = float(s @ u / (s @ s))
    e = u - k * s
    se = float(np.sqrt(np.mean(e * e) * correlation_time(e[:, None]) / (s @ s)))
    return k, se


def propeller_prediction(k_p, series):
    """Eq. (15) over a series' samples (N,)."""
    return k_p * effective_shafts(series.shafts)


def effective_shafts(shafts):
    """``vehicle.effective_shaft`` over (N, P) shaft speeds: (N,) rad/s."""
    total = np.sum(shafts * np.abs(shafts), axis=1)
    return np.sign(total) * np.sqrt(np.abs(total))


def manoeuvres(series, algorithm_1):
    """Mark the samples of a series Algorithm 1 calls a manoeuvre (``noise_level``).

    From the rudder, the effective shaft speed and the pitch, through ``algorithm_1`` (a
    ``ModelAiding``). Invalid samples count too: the fusion sees the whole mission.
    """
    return manoeuvring(algorithm_1.noise_level(), series.t, series.rudder,
                       effective_shafts(series.shafts), series.pitch)


def _manoeuvre_kinds(algorithm_1):
    """Algorithm 1 on each of its triggers alone: ``{kind: ModelAiding}``, those it has on.

    Each kind keeps its settle time, as the fusion inflates for. The rudder is always on.
    """
    off = {'rudder_threshold_deg': math.inf, 'shaft_step_fraction': None,
           'pitch_threshold_deg': None}
    kinds = {'turn': 'rudder_threshold_deg', 'speed_step': 'shaft_step_fraction',
             'pitch': 'pitch_threshold_deg'}
    return {kind: replace(algorithm_1, **{k: v for k, v in off.items() if k != field})
            for kind, field in kinds.items() if getattr(algorithm_1, field) is not None}


TAU_LAG_S = 1.0
"""s: the lag over which ``markov_time`` compares the error with itself (the model's
output interval by default, at which the filter sees it)."""
TAU_RANGE_S = (1.0, 3600.0)


def markov_time(errors, marks, dt, lag_s=TAU_LAG_S):
    """Correlation time (s, per column) of the errors where ``marks`` hold, or None.

    As a first-order Markov process's: ``ρ = 1 - E[(e(t + L) - e(t))²] / 2 E[e²]`` over the
    pairs ``lag_s`` apart both marked, within each run of ``errors`` (its marks alongside),
    and ``T = -L / ln ρ``, kept within ``TAU_RANGE_S`` (the least for an axis without error).
    None without such pairs.
    """
    lag = max(1, int(round(lag_s / dt)))
    steps, values = [], []
    for e, m in zip(errors, marks, strict=True):
        if len(e) > lag:
            both = m[lag:] & m[:-lag]
            steps.append((e[lag:] - e[:-lag])[both])
            values.append(e[m])
    if not steps or not sum(len(x) for x in steps):
        return None
    steps, values = np.concatenate(steps), np.concatenate(values)
    power = 2.0 * np.mean(values ** 2, axis=0)
    rho = 1.0 - np.divide(np.mean(steps ** 2, axis=0), power, out=np.full_like(power, np.inf),
                          where=power > 0.0)  # an error of nothing: the least T
    low, high = TAU_RANGE_S
    rho = np.clip(rho, math.exp(-lag * dt / low), math.exp(-lag * dt / high))
    return [float(-lag * dt / math.log(r)) for r in rho]


def validate(params, series, segment_s=20.0, algorithm_1=None):
    """Errors of the model as flown (surge and sway integrated, yaw rate measured) vs the data.

    Returns a dict: surge / sway / heave MAE and RMS (m/s) over whole runs; their RMS in the
    manoeuvres Algorithm 1 inflates the model's noise for (``algorithm_1``: the fusion's
    ``ModelAiding``, its defaults if None; None without one) and out of them, in steady flight
    (None without any); the share of the samples in manoeuvres and in turns (the rudder's
    alone); each kind of manoeuvre on its own, its share and RMS (``manoeuvre_kinds``: turn,
    speed_step, pitch, those Algorithm 1 looks at), which the pooled RMS averages; the
    correlation time of the error in the manoeuvres (``markov_time``); the yaw
    rate's MAE (rad/s) when the yaw row is also integrated open loop over ``segment_s``
    windows (REMUS-like hulls are directionally unstable, so open-loop yaw is
    only meaningful over short spans); the propeller model's surge MAE when
    ``params.model.propeller_gain`` is set; and the count.
    """
    model = KineticModel(params)
    series, excluded = in_flight(series)
    a1 = ModelAiding() if algorithm_1 is None else algorithm_1
    kinds = _manoeuvre_kinds(a1)
    errors, marks, kind_marks = [], [], {kind: [] for kind in kinds}
    for s in series:
        manoeuvre = manoeuvres(s, a1)
        of_kind = {kind: manoeuvres(s, alone) for kind, alone in kinds.items()}
        for a, b, data in whole_runs(s):
            sim = simulate(model, data, TRANSLATION)
            errors.append(np.column_stack([sim[:, :2, 0] - data.nu_r[:, :2, 0], s.w_r[a:b]]))
            marks.append(manoeuvre[a:b])
            for kind, marked in of_kind.items():
                kind_marks[kind].append(marked[a:b])
    e, manoeuvre = np.concatenate(errors), np.concatenate(marks)
    kind_marks = {kind: np.concatenate(m) for kind, m in kind_marks.items()}
    try:
        segments = batch(series, segment_s)
    except IdentificationError:  # held-out runs all shorter than a segment: no yaw window
        segments = None
    else:
        yaw = simulate(model, segments, (False, False, True))[:, YAW] - segments.nu_r[:, YAW]

    def rms(x):
        return float(np.sqrt(np.mean(x * x))) if len(x) else None
    out = {'surge_mae_m_s': float(np.mean(np.abs(e[:, 0]))),
           'sway_mae_m_s': float(np.mean(np.abs(e[:, 1]))),
           'surge_rms_m_s': rms(e[:, 0]), 'sway_rms_m_s': rms(e[:, 1]),
           'heave_rms_m_s': rms(e[:, 2]),
           'manoeuvre_share': float(np.mean(manoeuvre)),
           'turn_share': float(np.mean(kind_marks['turn'])),
           'manoeuvre_rms_m_s': [rms(e[manoeuvre, i]) for i in range(3)]
           if manoeuvre.any() else None,
           'manoeuvre_kinds': {kind: {'share': float(np.mean(m)),
                                      'rms_m_s': [rms(e[m, i]) for i in range(3)]
                                      if m.any() else None}
                               for kind, m in kind_marks.items()},
           'steady_rms_m_s': [rms(e[~manoeuvre, i]) for i in range(3)]
           if not manoeuvre.all() else None,
           'manoeuvre_tau_s': markov_time(errors, marks, series[0].dt),
           'yaw_rate_mae_rad_s': None if segments is None else float(np.mean(np.abs(yaw[1:]))),
           'yaw_rate_window_s': None if segments is None else
           (segments.nu_r.shape[0] - 1) * segments.dt,
           'samples': int(len(e)), 'excluded': excluded}
    k_p = params.model.propeller_gain
    if k_p is not None:
        u = np.concatenate([propeller_prediction(k_p, s)[s.valid] - s.nu_r[s.valid, 0]
                            for s in series])
        out['propeller_model_surge_mae_m_s'] = float(np.mean(np.abs(u)))
    return out
