"""The simulated water: the current's value and its rate along a path."""

import math

import numpy as np
import pytest

from model_aided_nav.sim.environment import Current, CurrentConfig


@pytest.mark.parametrize('config', [
    CurrentConfig(north_m_s=0.1, east_m_s=-0.05, amplitude_m_s=0.02, period_s=3000.0,
                  phase_deg=30.0, gradient_1_s=(1e-5, 2e-5, 2e-5, -1e-5)),
    CurrentConfig(north_m_s=0.1, east_m_s=-0.05, amplitude_m_s=0.02, period_s=3000.0,
                  rotation_deg_h=60.0, gradient_1_s=(1e-5, 2e-5, 2e-5, -1e-5)),
    CurrentConfig(north_m_s=0.0, east_m_s=0.15, rotation_deg_h=-90.0),
])
def test_the_rate_is_the_derivative_along_the_path(config):
    current = Current(config)
    v_north, v_east = 1.2, -0.7
    for t in (0.0, 400.0, 2900.0):
        def along(dt, t=t):
            return np.array(current.at(t + dt, 100.0 + v_north * dt, -50.0 + v_east * dt)[0])
        h = 0.5
        numeric = (along(h) - along(-h)) / (2.0 * h)
        rate = np.array(current.at(t, 100.0, -50.0, v_north, v_east)[1])
        np.testing.assert_allclose(rate, numeric, atol=1e-11)


def test_a_rotary_current_turns_at_its_rate_and_keeps_its_speed():
    current = Current(CurrentConfig(north_m_s=0.15, rotation_deg_h=60.0))
    for hours in (0.0, 0.5, 1.0, 3.0):
        n, e, d = current.at(hours * 3600.0, 0.0, 0.0)[0]
        assert math.hypot(n, e) == pytest.approx(0.15, rel=1e-12)
        assert math.degrees(math.atan2(e, n)) % 360.0 == pytest.approx(60.0 * hours % 360.0)
        assert d == 0.0


def test_without_rotation_the_current_is_the_tide_on_a_fixed_direction():
    config = CurrentConfig(north_m_s=0.03, east_m_s=0.04, amplitude_m_s=0.01, period_s=1000.0)
    value = Current(config).at(250.0, 0.0, 0.0)[0]  # the tide at its peak
    assert value == pytest.approx((0.036, 0.048, 0.0), abs=1e-15)
