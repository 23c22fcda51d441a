"""Trial-mission bags as time series for identification (and the surge network's dataset).

``read_series(bag, vehicle, reference)`` puts one bag on its actuator grid: the shaft speeds
and the effective rudder through the vehicle file's joint map and fin mixing, roll, pitch and
yaw rate, and the reference water-relative velocity:

- ``truth`` (simulated bags): ``sim/water_velocity``, ``sim/ground_truth``, ``sim/current``;
- ``nav`` (any bag with a DVL): the offline pipeline runs DVL-aided first, and the reference is
  the fused velocity minus a constant current fitted from the headings flown
  (``current_from_headings``; one for the bags of a trial flown in the same water, another
  for those flown hours or days apart), in body
  axes — what a user has on a real vehicle;
- ``dvl``: the same without the current (the user says it is negligible, or the headings flown
  cannot separate it).

``auto`` takes truth when the bag has it. Samples where an input is missing (gaps, rejected
messages) are marked invalid rather than bridged.
"""

from dataclasses import dataclass
import math
import os
import tempfile

import numpy as np

import msg_adapters as ad
from model_aided_nav.core import frames
from model_aided_nav.core import identification as ident
from model_aided_nav.core.actuators import HOLD_S, ActuatorHold
from model_aided_nav.core.identification import IdentificationError, Series
from model_aided_nav.core.vehicle import ModelInputError, actuator_inputs, model_actuators
from model_aided_nav.io import topics
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.io.vehicle_model import joint_map
from model_aided_nav.offline.evaluation import read_twists

REFERENCES = ('auto', 'truth', 'nav', 'dvl')
MAX_GAP_S = {'state': 0.5, 'current': 5.0, 'water': 0.5}  # interpolate across at most this,
GAP_INTERVALS = 2.5  # or this many of the stream's own median interval (a 2-Hz AHRS: 1.25 s)


@dataclass
class Streams:
    """Raw time series read from a bag (each sorted by stamp)."""

    actuator_t: np.ndarray
    rudder: np.ndarray
    shafts: np.ndarray
    state_t: np.ndarray       # attitude and rates (truth or fused)
    euler: np.ndarray         # (N, 3) roll, pitch, yaw (yaw unwrapped)
    omega_b: np.ndarray       # (N, 3) FRD, rad/s
    v_eb_n: np.ndarray        # (N, 3)
    current_t: np.ndarray
    current_n: np.ndarray     # (M, 3)
    water_t: np.ndarray = None  # reference water velocity when the bag has truth
    water_b: np.ndarray = None
    rejected_actuators: int = 0
    last_actuator_error: str = ''
    actuator_values: list = None  # every mapped actuator's value per sample (dicts, core names)
    actuator_period_s: float = None  # sent in parts: the slowest actuator's median interval


def _actuators(bag, vehicle, hold_s):
    joints = joint_map(vehicle)
    hold = ActuatorHold(model_actuators(vehicle.model), hold_s)
    t, rudder, shafts, values = [], [], [], []
    carried = {name: [] for name in hold.names}  # stamps of the messages carrying each
    rejected, error = 0, ''
    for record in bag.records({'actuators/joint_states': topics.INPUTS['actuators/joint_states']}):
        try:
            part = ad.actuators_from_joint_state(record.msg, joints)
            unread = [name for name in part.non_finite if name in hold.names]
            if unread:  # a fit takes no held value for a dropout, only for a part
                raise ad.MessageError(', '.join(unread), 'non-finite value')
            for name in hold.names:
                if name in part.values:
                    carried[name].append(part.t)
            sample = hold(part)
            if sample is None:  # a part, waiting for the others
                continue
            r, s = actuator_inputs(vehicle.model, sample.values)
        except (ad.MessageError, ModelInputError, ValueError) as err:
            rejected, error = rejected + 1, str(err)
            continue
        t.append(sample.t)
        rudder.append(r)
        shafts.append(s)
        values.append(sample.values)
    if not t:
        detail = f' ({rejected} rejected, last: {error})' if rejected else ''
        raise IdentificationError(f'{bag.path}: no usable actuators/joint_states messages'
                                  f'{detail}; the vehicle file maps joints '
                                  f'{sorted(j.joint for j in vehicle.joints.values())}')
    order = np.argsort(t, kind='stable')
    # Parts of one sample in messages of their own (``ActuatorHold``) come more often than
    # each actuator: the grid is the slowest actuator's. Whole messages keep their own.
    period = max((float(np.median(np.diff(np.sort(s)))) for s in carried.values()
                  if len(s) > 1), default=None) if hold.completed else None
    return (np.asarray(t)[order], np.asarray(rudder)[order], np.asarray(shafts)[order],
            rejected, error, [values[i] for i in order], period)


def _states(bag, topic):
    t, euler, omega, v = [], [], [], []
    for record in bag.records({topic: 'nav_msgs/msg/Odometry'}):
        nav = ad.nav_solution_from_odometry(record.msg, covariances=())
        t.append(nav.t)
        euler.append(frames.quat_to_euler(nav.q_n_b))
        omega.append(nav.omega_eb_b)
        v.append(nav.v_eb_n)
    if not t:
        raise IdentificationError(f'{bag.path}: no {topic} messages')
    euler = np.array(euler)
    euler[:, 2] = np.unwrap(euler[:, 2])
    return np.array(t), euler, np.array(omega), np.array(v)


def _read(bag_path, vehicle, reference, config, progress):
    """Everything of one bag but the current the ``nav`` reference fits: (parts, reference)."""
    if reference not in REFERENCES:
        raise ValueError(f'reference must be one of {REFERENCES}, got {reference!r}')
    with BagReader(bag_path) as bag:
        has_truth = all(topics.resolve(t) in bag.topics
                        for t in ('sim/ground_truth', 'sim/water_velocity'))
        if reference == 'auto':
            reference = 'truth' if has_truth else 'nav'
        if reference == 'truth' and not has_truth:
            raise IdentificationError(f'{bag_path}: --reference truth needs sim/ground_truth '
                                      'and sim/water_velocity')
        if reference in ('nav', 'dvl') and topics.resolve('dvl/twist') not in bag.topics:
            raise IdentificationError(f'{bag_path}: identification needs a DVL (dvl/twist) '
                                      'or simulator truth; the bag has neither')
        t_a, rudder, shafts, rejected, error, values, period = _actuators(
            bag, vehicle, HOLD_S if config is None else config.interfaces.actuator_hold_s)
        current = (np.zeros(0), np.zeros((0, 3)))
        water = (None, None)
        if reference == 'truth':
            state = _states(bag, 'sim/ground_truth')
            current = read_twists(bag, 'sim/current')
            water = read_twists(bag, 'sim/water_velocity')
    if reference in ('nav', 'dvl'):
        state = _navigate(bag_path, config, progress)
    return {'actuators': (t_a, rudder, shafts), 'state': state, 'current': current,
            'water': water, 'rejected': (rejected, error), 'values': values,
            'period': period}, reference


def _streams(parts, current_ne=None):
    """``Streams`` of ``_read``'s parts; ``current_ne`` (N, E m/s) held over the bag's states."""
    current = parts['current']
    if current_ne is not None:
        t = parts['state'][0]
        current = (t, np.tile([current_ne[0], current_ne[1], 0.0], (len(t), 1)))
    return Streams(*parts['actuators'], *parts['state'], *current, *parts['water'],
                   *parts['rejected'], parts['values'], parts['period'])


def read_streams(bag_path, vehicle, reference='auto', config=None, progress=None):
    """``(Streams, reference used)`` of one bag (its own current, with ``nav``)."""
    trial, left_out = read_trial([bag_path], vehicle, reference, config, progress)
    if left_out:
        raise IdentificationError(left_out[0][1])
    return trial[0][1:]


def read_trial(paths, vehicle, reference='auto', config=None, progress=None):
    """``([(path, Streams, reference used)], [(path, why left out)])`` of one trial's bags.

    ``reference`` is one for every bag or a list of them. A bag that cannot give data (no
    usable actuators, no DVL nor truth) is left out with the reason. The bags of the ``nav``
    reference flown in the same water share one current, fitted from all of them at once
    (``current_from_headings``): runs of a minute or two, each flown on one or two headings,
    cannot tell a current from a speed error alone, but a trial's runs together can;
    ``IdentificationError`` when they cannot either.
    """
    references = [reference] * len(paths) if isinstance(reference, str) else list(reference)
    read, left_out = [], []
    for path, ref in zip(paths, references, strict=True):
        try:
            read.append((path, *_read(path, vehicle, ref, config, progress)))
        except IdentificationError as err:
            left_out.append((path, str(err)))
    nav = [(parts['state'], *parts['actuators'][::2]) for _, parts, used in read
           if used == 'nav']
    currents = iter(current_from_headings(nav) if nav else ())
    return [(path, _streams(parts, next(currents) if used == 'nav' else None), used)
            for path, parts, used in read], left_out


MIN_HEADING_SPREAD = 0.5  # 1 - mean resultant length of the headings: 0 one way, 1 reciprocal
SAME_WATER_S = 3600.0
"""Runs less than this apart (s, from one's end to the next one's start) are flown in the
same water and share a current; a trial on another day, or after the tide has turned, gets
its own."""


def same_water(spans):
    """Return the group index of each run from its ``(start, end)`` times (s).

    Runs chained by gaps under ``SAME_WATER_S`` share one.
    """
    order = sorted(range(len(spans)), key=lambda i: spans[i][0])
    group, end, groups = -1, -math.inf, [0] * len(spans)
    for i in order:
        if group < 0 or spans[i][0] - end > SAME_WATER_S:
            group += 1
        groups[i] = group
        end = max(end, spans[i][1])
    return groups


def current_from_headings(runs):
    """Fit constant currents (N, E m/s) to DVL-aided ground velocities at several headings.

    ``runs`` are ``(state, actuator_t, shafts)`` of one trial's bags; returns (R, 2), one row
    per run: runs in the same water (``same_water``) share a current, and every group's runs
    together must fly spread headings; the speed map is one for all. A DVL-aided filter
    cannot see the current (nothing measures the water), so its estimate is the prior.
    Flying through a current at different headings can: the ground velocity is
    ``v_n = R(ψ) [f(û) cos θ, 0] + c_n`` with ``û = sqrt(Σ n|n|)`` (eq. 15's shape) and an
    unknown speed map ``f(û) = a û + b û²``; least squares in (a, b, c_N, c_E) separates a
    current fixed in n from a speed error fixed in b when the headings are spread (reciprocal
    tracks, a lawn-mower; over all the runs). Raises ``IdentificationError`` when they are not.
    """
    groups = same_water([(run[0][0][0], run[0][0][-1]) for run in runs])
    yaw, cos_pitch, u, v_level, group = [], [], [], [], []
    for ((t, euler, _, v_n), actuator_t, shafts), g in zip(runs, groups, strict=True):
        # Level flight only, as for the fit (ident.in_flight): steep or slow flight breaks f(û).
        v_b = np.array([frames.euler_to_rotmat(*e).T @ v
                        for e, v in zip(euler, v_n, strict=True)])
        aoa = np.degrees(np.arctan2(np.abs(v_b[:, 2]), np.abs(v_b[:, 0])))
        level = (aoa <= ident.MAX_ANGLE_OF_ATTACK_DEG) & (v_b[:, 0] >= ident.MIN_SURGE_M_S)
        i = np.clip(np.searchsorted(actuator_t, t[level]), 0, len(actuator_t) - 1)
        u.append(np.sqrt(np.abs(np.sum(shafts[i] * np.abs(shafts[i]), axis=1))))
        cos_pitch.append(np.cos(euler[level, 1]))
        yaw.append(euler[level, 2])
        v_level.append(v_n[level])
        group.append(np.full(int(level.sum()), g))
    yaw, cos_pitch, u = np.concatenate(yaw), np.concatenate(cos_pitch), np.concatenate(u)
    v_n, group = np.concatenate(v_level), np.concatenate(group)
    count = max(groups) + 1
    for g in range(count):
        heading = yaw[group == g]
        if len(heading) < 100:
            raise IdentificationError(f'only {len(heading)} fused states in level flight: too '
                                      'few to fit the current' + _of_group(g, count))
        spread = 1.0 - math.hypot(np.mean(np.cos(heading)), np.mean(np.sin(heading)))
        if spread < MIN_HEADING_SPREAD:
            raise IdentificationError(
                f'the headings flown are too alike (spread {spread:.2f} < '
                f'{MIN_HEADING_SPREAD}){_of_group(g, count)}: the current cannot be told from a '
                'speed error; fly reciprocal legs, or use --reference truth on simulated data')
    n = len(yaw)
    A = np.zeros((2 * n, 2 + 2 * count))
    for k, axis in enumerate((np.cos(yaw), np.sin(yaw))):
        rows = slice(k * n, (k + 1) * n)
        A[rows, 0], A[rows, 1] = axis * cos_pitch * u, axis * cos_pitch * u * u
        A[np.arange(n) + k * n, 2 + 2 * group + k] = 1.0
    b = np.concatenate([v_n[:, 0], v_n[:, 1]])
    currents = np.linalg.lstsq(A, b, rcond=None)[0][2:].reshape(count, 2)
    return currents[groups]


def _of_group(group, count):
    return '' if count == 1 else f' in the runs of water period {group + 1} of {count}'


def _navigate(bag_path, config, progress):
    """Run the DVL-aided pipeline; return the fused states of its output."""
    from model_aided_nav.offline.pipeline import run_offline
    from model_aided_nav.io.settings import load_nav_config

    config = load_nav_config(None) if config is None else config
    with tempfile.TemporaryDirectory(prefix='identify-') as tmp:
        out = os.path.join(tmp, 'nav')
        try:
            run_offline(bag_path, out, config, aiding='dvl', progress=progress)
        except ValueError as err:  # it never initialized: no reference from this bag
            raise IdentificationError(f'the DVL-aided reference: {err}') from None
        with BagReader(out) as bag:
            return _states(bag, 'nav/odometry')


def _interp(t, t_src, values, max_gap):
    """Linear interpolation of ``values`` (N, k) at ``t``; NaN where the bracket is too wide.

    Too wide: more than ``max_gap`` s or ``GAP_INTERVALS`` of the stream's median interval,
    whichever is longer, so that a stream logged at 2 Hz is not half invalid.
    """
    if len(t_src) > 1:
        max_gap = max(max_gap, GAP_INTERVALS * float(np.median(np.diff(t_src))))
    out = np.column_stack([np.interp(t, t_src, values[:, i]) for i in range(values.shape[1])])
    i = np.clip(np.searchsorted(t_src, t), 1, len(t_src) - 1)
    wide = (t_src[i] - t_src[i - 1] > max_gap) | (t < t_src[0]) | (t > t_src[-1])
    out[wide] = np.nan
    return out


def actuator_interval(streams):
    """Return the actuators' median interval (s): their rate, whatever their stamps' jitter.

    Actuators published in messages of their own: the slowest one's.
    """
    if streams.actuator_period_s is not None:
        return streams.actuator_period_s
    return float(np.median(np.diff(streams.actuator_t))) if len(streams.actuator_t) > 1 \
        else float('nan')


def to_series(streams, source, dt=None):
    """Resample ``Streams`` onto a uniform grid of ``dt`` s (default: the actuators' rate).

    Several bags fitted together share one ``dt`` (``identify`` gives the longest of theirs):
    logs of one vehicle differ by milliseconds in their median intervals.
    """
    s = streams
    if len(s.actuator_t) < 3:
        raise IdentificationError(f'{source}: fewer than 3 actuator samples')
    dt = actuator_interval(s) if dt is None else float(dt)
    if not dt > 0.0:
        raise IdentificationError(f'{source}: actuator stamps do not advance')
    t = s.actuator_t[0] + dt * np.arange(int(math.floor((s.actuator_t[-1] - s.actuator_t[0])
                                                        / dt + 1e-6)) + 1)
    # Actuators: each grid point's sample, the latest less than half an interval after it (a
    # grid of the median interval drifts from the stamps: float seconds near 1.6e9 are
    # quantized to 0.24 µs, 0.17 ms in 3 min at 10 Hz; and stamps jitter), if it is recent.
    i = np.searchsorted(s.actuator_t, t + 0.5 * dt, side='left') - 1
    fresh = (i >= 0) & (t - s.actuator_t[np.clip(i, 0, None)] < 1.5 * dt)
    i = np.clip(i, 0, None)
    rudder, shafts = s.rudder[i], s.shafts[i]
    euler = _interp(t, s.state_t, s.euler, MAX_GAP_S['state'])
    omega = _interp(t, s.state_t, s.omega_b, MAX_GAP_S['state'])
    if s.water_t is not None:
        water = _interp(t, s.water_t, s.water_b, MAX_GAP_S['water'])
    else:  # the fused velocity less the current, in body axes
        if len(s.current_t):
            c_n = _interp(t, s.current_t, s.current_n, MAX_GAP_S['current'])
        else:
            c_n = np.zeros((len(t), 3))
        R_n_b = np.array([frames.euler_to_rotmat(*e) if np.all(np.isfinite(e))
                          else np.full((3, 3), np.nan) for e in euler])
        v_n = _interp(t, s.state_t, s.v_eb_n, MAX_GAP_S['state'])
        water = np.einsum('nji,nj->ni', R_n_b, v_n - c_n)
    nu_r = np.column_stack([water[:, 0], water[:, 1], omega[:, 2]])
    valid = fresh & np.all(np.isfinite(np.column_stack([nu_r, water, euler])), axis=1)
    return Series(source=str(source), t=t, dt=dt, valid=valid, nu_r=np.nan_to_num(nu_r),
                  w_r=np.nan_to_num(water[:, 2]), roll=np.nan_to_num(euler[:, 0]),
                  pitch=np.nan_to_num(euler[:, 1]), rudder=rudder, shafts=shafts)


def read_series(bag_path, vehicle, reference='auto', config=None, progress=None, dt=None):
    """``(Series, reference used, Streams)`` of one bag (see the module doc)."""
    streams, used = read_streams(bag_path, vehicle, reference, config, progress)
    return to_series(streams, bag_path, dt), used, streams
