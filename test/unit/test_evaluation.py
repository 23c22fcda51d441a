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


def gauss_markov(rng, n, tau, draws):
    """``draws`` unit Gauss-Markov errors (n, 2) of correlation time ``tau`` stamps."""
    from scipy.signal import lfilter
    a = np.exp(-1.0 / tau)
    w = rng.standard_normal((draws, n, 2))
    w[:, 1:] *= np.sqrt(1.0 - a * a)  # the first stamp from the stationary distribution
    return lfilter([1.0], [1.0, -a], w, axis=1)


def test_the_nees_interval_holds_a_consistent_filter_whose_error_lasts():
    """A window's NEES is few draws when its error lasts: the interval says how few.

    Unit Gauss-Markov errors with a correlation time of a tenth of the 1800-stamp window
    (as a current error gives over an outage): ν is about 2 T / τ = 20 (measured 24.8) and
    95 % of the windows' NEES per dof should fall inside their interval (measured 183 of
    200); a white error has ν near 2 n (3599); a bias that lasts the window is a few draws
    (3.0).
    """
    rng = np.random.default_rng(3)
    n, tau = 1800, 180.0
    P = np.tile(np.eye(2), (n, 1, 1))
    inside, nus = 0, []
    for e in gauss_markov(rng, n, tau, 200):
        s = summary(track(e, P))
        lo, hi = s['nees_per_dof_95']
        inside += lo <= s['nees_per_dof'] <= hi
        nus.append(s['nees_dof'])
    assert inside >= 180, inside
    assert np.median(nus) == pytest.approx(2 * n / tau, rel=0.3)
    white = summary(track(rng.standard_normal((n, 2)), P))
    assert white['nees_dof'] > n and white['nees_per_dof_95'][1] < 1.1
    bias = summary(track(np.tile([1.0, -0.5], (n, 1)) + 0.01 * rng.standard_normal((n, 2)), P))
    assert bias['nees_dof'] < 6 and bias['nees_per_dof_95'][1] > 2
