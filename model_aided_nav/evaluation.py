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
    """Stamps (s), (lat, lon, h) and NED covariances of a NavSatFix topic."""
    t, position, cov = [], [], []
    with BagReader(path) as bag:
        for record in bag.records({topic: 'sensor_msgs/msg/NavSatFix'}):
            fix = ad.fix_from_navsat(record.msg)
            t.append(fix.t)
            position.append((fix.lat, fix.lon, fix.h))
            cov.append(np.diag(fix.cov_ned) if fix.cov_ned is not None else np.full(3, np.nan))
    return np.array(t), np.array(position), np.array(cov)


def track(estimate_bag, truth_bag=None):
    """``Track`` of ``nav/fix`` in ``estimate_bag`` against the truth (default: same bag)."""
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
    return Track(t, error, np.sqrt(cov))
