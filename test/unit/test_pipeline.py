"""The offline pipeline's start from truth: the drawn initial error and its covariance."""

import math

import numpy as np

from model_aided_nav.core.eskf import LAYOUT as L
from model_aided_nav.core.fusion_config import FusionConfig
from model_aided_nav.offline.pipeline import draw_initial_error, widened

A_KIT = {'vel': 0.1, 'att_deg': 2.5, 'ba_mg': 15.0, 'bg_deg_h': 15.0}  # the A-KIT paper's


def test_the_initial_covariance_is_as_wide_as_the_errors_drawn():
    """Drawn from the paper's σ, the filter's own (navigation-grade) P would be 10-3000× tight."""
    P0 = FusionConfig().initial_covariance()
    sigma = np.sqrt(np.diag(widened(P0, A_KIT)))
    assert np.all(sigma[L.v] >= 0.5)  # the configured 0.5 m/s is wider already: kept
    np.testing.assert_allclose(sigma[L.att], math.radians(2.5))
    np.testing.assert_allclose(sigma[L.ba], 15.0 * 9.80665e-3)
    np.testing.assert_allclose(sigma[L.bg], math.radians(15.0) / 3600.0)
    np.testing.assert_array_equal(sigma[L.p], np.sqrt(np.diag(P0))[L.p])
    errors = np.array([np.r_[e['vel'], e['att'], e['ba'], e['bg']] for e in (
        draw_initial_error(np.random.default_rng(seed), A_KIT) for seed in range(400))])
    drawn = errors.std(axis=0)
    np.testing.assert_allclose(drawn, np.r_[[0.1] * 3, sigma[L.att], sigma[L.ba], sigma[L.bg]],
                               rtol=0.12)
