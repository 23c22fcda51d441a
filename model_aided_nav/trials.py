"""Trial-mission bags as time series for identification (and the surge network's dataset).

``read_series(bag, vehicle, reference)`` puts one bag on its actuator grid: the shaft speeds
and the effective rudder through the vehicle file's joint map and fin mixing, roll, pitch and
yaw rate, the current in body axes, and the reference water-relative velocity:

- ``truth`` (simulated bags): ``sim/water_velocity``, ``sim/ground_truth``, ``sim/current``;
- ``nav`` (any bag with a DVL): the offline pipeline runs DVL-aided first, and the reference is
  the fused velocity minus the fused current, in body axes — what a user has on a real vehicle.

``auto`` takes truth when the bag has it. Samples where an input is missing (gaps, rejected
messages) are marked invalid rather than bridged.
"""

from dataclasses import dataclass
import math
import os
import tempfile

import numpy as np

import msg_adapters as ad
from model_aided_nav import topics
from model_aided_nav.bagio import BagReader
from model_aided_nav.core import frames
from model_aided_nav.core.identification import IdentificationError, Series
from model_aided_nav.core.vehicle import ModelInputError, actuator_inputs
from model_aided_nav.vehicle_io import joint_map

REFERENCES = ('auto', 'truth', 'nav')
MAX_GAP_S = {'state': 0.5, 'current': 5.0, 'water': 0.5}  # interpolate across at most this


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


def _actuators(bag, vehicle):
    joints = joint_map(vehicle)
    t, rudder, shafts = [], [], []
    rejected, error = 0, ''
    for record in bag.records({'actuators/joint_states': topics.INPUTS['actuators/joint_states']}):
        try:
            sample = ad.actuators_from_joint_state(record.msg, joints)
            r, s = actuator_inputs(vehicle.model, sample.values)
        except (ad.MessageError, ModelInputError, ValueError) as err:
            rejected, error = rejected + 1, str(err)
            continue
        t.append(sample.t)
        rudder.append(r)
        shafts.append(s)
    if not t:
        detail = f' ({rejected} rejected, last: {error})' if rejected else ''
        raise IdentificationError(f'{bag.path}: no usable actuators/joint_states messages'
                                  f'{detail}; the vehicle file maps joints '
                                  f'{sorted(j.joint for j in vehicle.joints.values())}')
    order = np.argsort(t, kind='stable')
    return (np.asarray(t)[order], np.asarray(rudder)[order], np.asarray(shafts)[order],
            rejected, error)


def _states(bag, topic):
    t, euler, omega, v = [], [], [], []
    for record in bag.records({topic: 'nav_msgs/msg/Odometry'}):
        nav = ad.nav_solution_from_odometry(record.msg)
        t.append(nav.t)
        euler.append(frames.quat_to_euler(nav.q_n_b))
        omega.append(nav.omega_eb_b)
        v.append(nav.v_eb_n)
    if not t:
        raise IdentificationError(f'{bag.path}: no {topic} messages')
    euler = np.array(euler)
    euler[:, 2] = np.unwrap(euler[:, 2])
    return np.array(t), euler, np.array(omega), np.array(v)


def _twists(bag, topic, stamped):
    t, v = [], []
    kind = 'geometry_msgs/msg/TwistStamped' if stamped else \
        'geometry_msgs/msg/TwistWithCovarianceStamped'
    for record in bag.records({topic: kind}):
        if stamped:
            frame = 'enu' if topic == 'sim/current' else 'flu'
            axes = 'world' if topic == 'sim/current' else 'body'
            sample = ad.velocity_from_twist_stamped(record.msg, frame, axes)
        else:
            sample = ad.velocity_from_twist(record.msg, 'enu', 'world')
        t.append(sample.t)
        v.append(sample.v)
    return np.array(t), np.array(v).reshape(-1, 3)


def read_streams(bag_path, vehicle, reference='auto', config=None, progress=None):
    """``(Streams, reference used)`` of one bag."""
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
        if reference == 'nav' and topics.resolve('dvl/twist') not in bag.topics:
            raise IdentificationError(f'{bag_path}: identification needs a DVL (dvl/twist) '
                                      'or simulator truth; the bag has neither')
        t_a, rudder, shafts, rejected, error = _actuators(bag, vehicle)
        if reference == 'truth':
            state = _states(bag, 'sim/ground_truth')
            current = _twists(bag, 'sim/current', stamped=True)
            water = _twists(bag, 'sim/water_velocity', stamped=True)
    if reference == 'nav':
        state, current = _navigate(bag_path, config, progress)
        water = (None, None)
    return Streams(t_a, rudder, shafts, *state, *current, *water, rejected, error), reference


def _navigate(bag_path, config, progress):
    """Run the DVL-aided pipeline; the fused states and currents of its output."""
    from model_aided_nav.pipeline import run_offline
    from model_aided_nav.settings import load_nav_config

    config = load_nav_config(None) if config is None else config
    with tempfile.TemporaryDirectory(prefix='identify-') as tmp:
        out = os.path.join(tmp, 'nav')
        run_offline(bag_path, out, config, aiding='dvl', progress=progress)
        with BagReader(out) as bag:
            return _states(bag, 'nav/odometry'), _twists(bag, 'nav/current', stamped=False)


def _interp(t, t_src, values, max_gap):
    """Linear interpolation of ``values`` (N, k) at ``t``; NaN where the bracket is too wide."""
    out = np.column_stack([np.interp(t, t_src, values[:, i]) for i in range(values.shape[1])])
    i = np.clip(np.searchsorted(t_src, t), 1, len(t_src) - 1)
    wide = (t_src[i] - t_src[i - 1] > max_gap) | (t < t_src[0]) | (t > t_src[-1])
    out[wide] = np.nan
    return out


def to_series(streams, source):
    """Resample ``Streams`` onto a uniform grid at the actuator rate (a ``Series``)."""
    s = streams
    if len(s.actuator_t) < 3:
        raise IdentificationError(f'{source}: fewer than 3 actuator samples')
    dt = float(np.median(np.diff(s.actuator_t)))
    if not dt > 0.0:
        raise IdentificationError(f'{source}: actuator stamps do not advance')
    t = s.actuator_t[0] + dt * np.arange(int(math.floor((s.actuator_t[-1] - s.actuator_t[0])
                                                        / dt + 1e-6)) + 1)
    # Actuators: the latest sample at or before each grid point, if it is recent.
    i = np.searchsorted(s.actuator_t, t + 1e-6 * dt, side='right') - 1
    fresh = (i >= 0) & (t - s.actuator_t[np.clip(i, 0, None)] < 1.5 * dt)
    i = np.clip(i, 0, None)
    rudder, shafts = s.rudder[i], s.shafts[i]
    euler = _interp(t, s.state_t, s.euler, MAX_GAP_S['state'])
    omega = _interp(t, s.state_t, s.omega_b, MAX_GAP_S['state'])
    if len(s.current_t):
        c_n = _interp(t, s.current_t, s.current_n, MAX_GAP_S['current'])
    else:
        c_n = np.zeros((len(t), 3))
    R_n_b = np.array([frames.euler_to_rotmat(*e) if np.all(np.isfinite(e))
                      else np.full((3, 3), np.nan) for e in euler])
    c_b = np.einsum('nji,nj->ni', R_n_b, c_n)
    if s.water_t is not None:
        water = _interp(t, s.water_t, s.water_b, MAX_GAP_S['water'])
    else:
        v_n = _interp(t, s.state_t, s.v_eb_n, MAX_GAP_S['state'])
        water = np.einsum('nji,nj->ni', R_n_b, v_n - c_n)
    nu_r = np.column_stack([water[:, 0], water[:, 1], omega[:, 2]])
    valid = fresh & np.all(np.isfinite(np.column_stack([nu_r, water, euler, c_b])), axis=1)
    return Series(source=str(source), t=t, dt=dt, valid=valid, nu_r=np.nan_to_num(nu_r),
                  w_r=np.nan_to_num(water[:, 2]), roll=np.nan_to_num(euler[:, 0]),
                  pitch=np.nan_to_num(euler[:, 1]), current_b=np.nan_to_num(c_b[:, :2]),
                  rudder=rudder, shafts=shafts)


def read_series(bag_path, vehicle, reference='auto', config=None, progress=None):
    """``(Series, reference used, Streams)`` of one bag (see the module doc)."""
    streams, used = read_streams(bag_path, vehicle, reference, config, progress)
    return to_series(streams, bag_path), used, streams
