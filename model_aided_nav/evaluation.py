"""Navigation error against a reference: the numbers behind ``evaluate`` and the tests.

The estimate is ``nav/fix`` (geodetic, with its NED covariance); the reference is
``sim/ground_truth_fix`` in the same or another bag, interpolated to the estimate's stamps.
No map origin has to be shared: both are geodetic, and errors are NED metres at the truth.
"""

from dataclasses import dataclass

import numpy as np

import msg_adapters as ad
from model_aided_nav.bagio import BagReader
from model_aided_nav.core import earth


@dataclass
class Track:
    """Errors along a run: stamps (s), NED error (m, estimate minus truth), NED σ (m)."""

    t: np.ndarray
    error_ned: np.ndarray
    sigma_ned: np.ndarray

    @property
    def horizontal(self):
        """Horizontal error, m."""
        return np.hypot(self.error_ned[:, 0], self.error_ned[:, 1])

    def window(self, start, end):
        """Return the part of the track with ``start <= t < end``."""
        keep = (self.t >= start) & (self.t < end)
        return Track(self.t[keep], self.error_ned[keep], self.sigma_ned[keep])


def read_fixes(path, topic):
    """Stamps (s), (lat, lon, h) and NED covariances (N, 3, 3; NaN if none) of a NavSatFix."""
    t, position, cov = [], [], []
    with BagReader(path) as bag:
        for record in bag.records({topic: 'sensor_msgs/msg/NavSatFix'}):
            fix = ad.fix_from_navsat(record.msg)
            t.append(fix.t)
            position.append((fix.lat, fix.lon, fix.h))
            cov.append(fix.cov_ned if fix.cov_ned is not None else np.full((3, 3), np.nan))
    return np.array(t), np.array(position), np.array(cov)


def track(estimate_bag, truth_bag=None):
    """``Track`` of ``nav/fix`` in ``estimate_bag`` against the truth (default: same bag)."""
    return _track(estimate_bag, truth_bag)[0]


def _track(estimate_bag, truth_bag):
    """``Track`` and the estimate's full NED covariances at its stamps."""
    t, est, cov = read_fixes(estimate_bag, 'nav/fix')
    t_ref, ref, _ = read_fixes(truth_bag or estimate_bag, 'sim/ground_truth_fix')
    if len(t) == 0 or len(t_ref) < 2:
        raise ValueError(f'{estimate_bag}: needs nav/fix and sim/ground_truth_fix')
    keep = (t >= t_ref[0]) & (t <= t_ref[-1])
    t, est, cov = t[keep], est[keep], cov[keep]
    truth = np.column_stack([np.interp(t, t_ref, ref[:, i]) for i in range(3)])
    datum = earth.Datum(float(truth[0, 0]), float(truth[0, 1]), 0.0)
    error = earth.geodetic_to_ned(est[:, 0], est[:, 1], est[:, 2], datum) - \
        earth.geodetic_to_ned(truth[:, 0], truth[:, 1], truth[:, 2], datum)
    return Track(t, error, np.sqrt(np.diagonal(cov, axis1=1, axis2=2))), cov


def _odometry(path, topic):
    t, v, P = [], [], []
    with BagReader(path) as bag:
        for record in bag.records({topic: 'nav_msgs/msg/Odometry'}):
            nav = ad.nav_solution_from_odometry(record.msg)
            t.append(nav.t)
            v.append(nav.v_eb_n)
            P.append(nav.P_v_n)
    return np.array(t), np.array(v), np.array(P)


@dataclass
class Consistency:
    """Normalized estimation error squared along a run (3-D position and NED velocity).

    ``nees_position[k] = e_kᵀ P_k⁻¹ e_k`` is χ²(3) for a consistent filter; ``inside_1sigma``
    says whether the horizontal error is within the horizontal 1σ bound
    ``sqrt(σ_N² + σ_E²)`` (63 % of the time for a consistent, circular error).
    """

    t: np.ndarray
    nees_position: np.ndarray
    nees_velocity: np.ndarray
    inside_1sigma: np.ndarray


def consistency(estimate_bag, truth_bag=None):
    """``Consistency`` of ``nav/fix`` and ``nav/odometry`` against the simulator's truth."""
    truth_bag = truth_bag or estimate_bag
    errors, P = _track(estimate_bag, truth_bag)
    e = errors.error_ned
    nees_p = np.einsum('ki,kij,kj->k', e, np.linalg.inv(P), e)
    t_v, v, P_v = _odometry(estimate_bag, 'nav/odometry')
    t_ref, v_ref, _ = _odometry(truth_bag, 'sim/ground_truth')
    index = np.searchsorted(t_v, errors.t)
    index = np.clip(index, 0, len(t_v) - 1)
    v, P_v = v[index], P_v[index]
    truth_v = np.column_stack([np.interp(errors.t, t_ref, v_ref[:, i]) for i in range(3)])
    dv = v - truth_v
    nees_v = np.einsum('ki,kij,kj->k', dv, np.linalg.inv(P_v), dv)
    sigma_h = np.sqrt(P[:, 0, 0] + P[:, 1, 1])
    return Consistency(errors.t, nees_p, nees_v, errors.horizontal <= sigma_h)
