"""Sensor mountings as TF states them: child in base_link, FLU, quaternion or roll/pitch/yaw."""

import math

import numpy as np
import pytest

from model_aided_nav.core import aiding, eskf, frames, strapdown
from model_aided_nav.core.config import ConfigError, from_mapping
from model_aided_nav.core.mounting import Mounting
from model_aided_nav.core.types import VelocitySample

# The LAUV spec sheet's DVL: dvl_link yawed +45 deg about base_link +z, 0.3 m aft, 0.1 m below.
DVL = {'translation_m': [-0.3, 0.0, -0.1], 'quaternion_xyzw': [0.0, 0.0, 0.3826834, 0.9238795]}


def test_a_quaternion_and_roll_pitch_yaw_say_the_same():
    q = from_mapping(Mounting, DVL)
    rpy = from_mapping(Mounting, {'translation_m': [-0.3, 0.0, -0.1], 'rpy_deg': [0, 0, 45]})
    np.testing.assert_allclose(q.R_base_sensor(), rpy.R_base_sensor(), atol=1e-7)
    # +45 deg about FLU z (counter-clockwise from above) is -45 deg of FRD yaw.
    np.testing.assert_allclose(q.R_b_s(), frames.euler_to_rotmat(0.0, 0.0, -math.pi / 4),
                               atol=1e-7)
    np.testing.assert_allclose(q.r_b_m(), [-0.3, 0.0, 0.1])
    imu = Mounting(translation_m=(0.1, 0.2, 0.0))
    np.testing.assert_allclose(q.r_b_m(imu), [-0.4, 0.2, 0.1])


def test_bad_mountings_name_the_key():
    with pytest.raises(ConfigError, match='not both'):
        from_mapping(Mounting, {**DVL, 'rpy_deg': [0.0, 0.0, 45.0]})
    with pytest.raises(ConfigError, match='not a unit quaternion'):
        from_mapping(Mounting, {'quaternion_xyzw': [0.0, 0.0, 0.5, 0.5]})
    with pytest.raises(ConfigError, match='translation_m'):
        from_mapping(Mounting, {'translation_m': [0.0, 0.0]})


def test_the_dvl_model_reads_a_tf_mounting_as_the_spec_sheet_writes_the_dvl():
    """The spec: v_dvl = R(q)ᵀ (v_base + ω × r) in base_link FLU; the core predicts the same."""
    mounting = from_mapping(Mounting, DVL)
    R_n_b = frames.euler_to_rotmat(0.02, -0.05, 1.1)
    v_n, omega_b = np.array([1.2, 0.4, 0.05]), np.array([0.01, -0.02, 0.15])
    nav = strapdown.NavState.from_arrays(math.radians(59.48), math.radians(10.47), -12.0, v_n,
                                         frames.rotmat_to_quat(R_n_b))
    zero = np.zeros(3)
    nominal = eskf.Nominal(nav, zero, zero, zero, zero, np.zeros(4))
    # omega_ib = omega_nb + R_b_n (earth and transport rate): what the filter gives the model
    omega_ib = omega_b + R_n_b.T @ aiding.omega_in_n(nav)
    F = frames.R_FLU_FRD
    v_base_flu = F @ (R_n_b.T @ v_n)
    r_flu = np.array(DVL['translation_m'])
    spec = mounting.R_base_sensor().T @ (v_base_flu + np.cross(F @ omega_b, r_flu))
    measured = VelocitySample(t=0.0, v=F @ spec)  # the dvl_link FLU message, read as FRD
    m = aiding.dvl(nominal, measured, omega_ib, mounting.R_b_s().T, mounting.r_b_m(),
                   aiding.Noise(0.01))
    np.testing.assert_allclose(m.y, zero, atol=1e-12)
