"""The outage figures ``evaluate`` reports: horizontal NEES per dof and the 1σ-ellipse share."""

import numpy as np
import pytest

from model_aided_nav.offline.evaluation import Track, summary


def track(errors, covariances):
    n = len(errors)
    error = np.column_stack([errors, np.zeros(n)])
    return Track(np.arange(n, dtype=float), error, np.ones((n, 3)), np.zeros((n, 3)),
                 covariances)


def test_a_consistent_error_gives_one_per_dof_and_39_percent_in_the_ellipse():
    rng = np.random.default_rng(7)
    P = np.array([[9.0, 3.0], [3.0, 4.0]])  # correlated north and east
    e = rng.multivariate_normal([0.0, 0.0], P, 20000)
    s = summary(track(e, np.tile(P, (len(e), 1, 1))))
    assert s['nees_per_dof'] == pytest.approx(1.0, abs=0.03)
    assert s['within_1sigma_ellipse'] == pytest.approx(1.0 - np.exp(-0.5), abs=0.01)
    doubled = summary(track(e, np.tile(4.0 * P, (len(e), 1, 1))))  # a 2x-conservative 1σ
    assert doubled['nees_per_dof'] == pytest.approx(0.25, abs=0.01)


def test_stamps_without_a_usable_covariance_are_left_out_not_fatal():
    P = np.tile(4.0 * np.eye(2), (4, 1, 1))
    P[1], P[2] = np.nan, 0.0  # no covariance in the message; a zero one
    s = summary(track(np.tile([1.0, 0.0], (4, 1)), P))
    assert s['nees_per_dof'] == pytest.approx(0.125) and s['within_1sigma_ellipse'] == 1.0
    none = summary(track(np.ones((3, 2)), np.full((3, 2, 2), np.nan)))
    assert none['nees_per_dof'] is None and none['within_1sigma_ellipse'] is None
