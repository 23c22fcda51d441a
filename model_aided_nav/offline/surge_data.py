"""The surge network's dataset: trial bags → feature rows, targets and windows (DL paper).

``read_mission(bag, vehicle, spec, rate_hz, reference)`` reads a bag through ``trials`` (the
same reading identification does; ``read_missions`` the bags of one trial together) and puts
it on the network's grid with the very
``FeatureSampler`` the vehicle runs, so training sees the rows the node will compute. The
target is the water-relative surge: simulator truth, or the DVL-aided navigation minus a
current fitted from the headings (``nav``), or without it (``dvl``: the user says the current
is negligible). ``windows`` cuts the rows into the network's input windows; a window never
spans an invalid row.
"""

from collections import Counter
from dataclasses import dataclass
import heapq

import numpy as np

from model_aided_nav.core.identification import IdentificationError
from model_aided_nav.core.surge_net import FeatureSampler, SamplerConfig
from model_aided_nav.offline import trials

MIN_VALID_FRACTION = 0.5
DEFAULT_SAMPLER = SamplerConfig()


class SurgeDataError(ValueError):
    """A bag cannot give a dataset (names the bag and the missing input)."""


@dataclass
class Mission:
    """One bag on the network's grid: rows (K, F) NaN where invalid, target (K,) NaN likewise."""

    source: str
    reference: str
    t: np.ndarray
    X: np.ndarray
    y: np.ndarray
    series: object  # the trials.Series behind the target (the kinetic model's input)
    invalid_reasons: dict
    euler: np.ndarray = None  # (K, 3) roll, pitch, yaw (rad) of the reference state at t

    @property
    def valid(self):
        """Ticks with a full feature row and a target."""
        return np.all(np.isfinite(self.X), axis=1) & np.isfinite(self.y)


def read_mission(bag_path, vehicle, spec, rate_hz, reference='auto', config=None,
                 sampler=DEFAULT_SAMPLER, progress=None):
    """Read one bag as a ``Mission``; ``SurgeDataError`` names a missing input or reference."""
    return read_missions([bag_path], vehicle, spec, rate_hz, reference, config, sampler,
                         progress)[0]


def read_missions(paths, vehicle, spec, rate_hz, reference='auto', config=None,
                  sampler=DEFAULT_SAMPLER, progress=None):
    """Return a ``Mission`` per bag of one trial (``trials.read_trial``: a current per water)."""
    try:
        trial, left_out = trials.read_trial(paths, vehicle, reference, config, progress)
        if left_out:
            raise SurgeDataError('; '.join(why for _, why in left_out))
        return [_mission(path, streams, used, trials.to_series(streams, path), vehicle, spec,
                         rate_hz, sampler) for path, streams, used in trial]
    except IdentificationError as err:
        raise SurgeDataError(str(err)) from None


def _mission(bag_path, streams, used, series, vehicle, spec, rate_hz, sampler):
    t, X, reasons = sample_rows(spec, rate_hz, streams, sampler)
    joints = {name: j.joint for name, j in vehicle.joints.items()}
    if not len(t) or np.mean(np.all(np.isfinite(X), axis=1)) < MIN_VALID_FRACTION:
        reason, n = reasons.most_common(1)[0] if reasons else ('no grid time', 0)
        raise SurgeDataError(
            f'{bag_path}: {n} of {len(t)} feature rows could not be formed ({reason}); the '
            f'network needs fins {list(spec.fins)} and propellers {list(spec.propellers)} '
            f'(joint names {joints}) in actuators/joint_states, and the attitude')
    y = _target(series, t)
    euler = np.column_stack([np.interp(t, streams.state_t, streams.euler[:, i])
                             for i in range(3)])
    return Mission(str(bag_path), used, t, X, y, series, dict(reasons), euler)


def sample_rows(spec, rate_hz, streams, sampler=DEFAULT_SAMPLER):
    """Run ``FeatureSampler`` over a bag's streams in stamp order: ``(t, X, reasons)``."""
    s = FeatureSampler(spec, rate_hz, sampler)
    actuators = ((t, 0, v) for t, v in zip(streams.actuator_t, streams.actuator_values,
                                           strict=True))
    states = ((t, 1, (w, e[1])) for t, w, e in zip(streams.state_t, streams.omega_b,
                                                   streams.euler, strict=True))
    out = []
    for t, kind, value in heapq.merge(actuators, states, key=lambda e: (e[0], e[1])):
        if kind == 0:
            out += s.push_actuators(t, value)
        else:
            out += s.push_state(t, *value)
    reasons = Counter(reason for _, row, reason in out if row is None)
    F = len(spec.names)
    X = np.array([row if row is not None else np.full(F, np.nan) for _, row, _ in out])
    return np.array([t for t, _, _ in out]), X.reshape(len(out), F), reasons


def _target(series, t):
    """Interpolate the reference surge at ``t`` on the series grid; NaN unless both ends valid."""
    i = np.clip(np.searchsorted(series.t, t), 1, len(series.t) - 1)
    ok = series.valid[i] & series.valid[i - 1] & (t >= series.t[0]) & (t <= series.t[-1])
    y = np.interp(t, series.t, series.nu_r[:, 0])
    return np.where(ok, y, np.nan)


def windows(mission, window):
    """``(end index (N,), X (N, window, F), y (N,))``: every window of valid rows."""
    rows_ok = np.all(np.isfinite(mission.X), axis=1)
    run = np.zeros(len(rows_ok), dtype=int)  # valid rows ending at each tick
    count = 0
    for k, ok in enumerate(rows_ok):
        count = count + 1 if ok else 0
        run[k] = count
    ends = np.flatnonzero((run >= window) & np.isfinite(mission.y))
    X = np.stack([mission.X[k - window + 1:k + 1] for k in ends]) if len(ends) else \
        np.zeros((0, window, mission.X.shape[1]))
    return ends, X, mission.y[ends]
