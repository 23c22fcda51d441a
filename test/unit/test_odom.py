"""The odom frame: continuous through the filter's corrections, map -> odom taking them."""

import math

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.core.odom import OdomFrame


def pose(yaw_deg, roll_deg, p):
    return frames.euler_to_rotmat(math.radians(roll_deg), 0.0, math.radians(yaw_deg)), \
        np.asarray(p, float)


def test_odom_is_continuous_and_map_odom_composes_back_to_map():
    """A vehicle turning and moving; at each of 2000 fused states the map pose jumps.

    Between fused states the prediction moves by the vehicle's motion (a body-frame step);
    at each, the filter's correction moves it by up to a metre and a tenth of a degree.
    """
    rng = np.random.default_rng(1)
    odom = OdomFrame()
    step_R = frames.euler_to_rotmat(0.0, 0.0, math.radians(0.3))
    step_p = np.array([0.15, 0.0, 0.01])  # body FRD, per fused period
    R_a, p_a = pose(20.0, 2.0, [0.0, 0.0, 30.0])
    for _ in range(2000):
        R_b, p_b = R_a @ step_R, p_a + R_a @ step_p  # predicted on from the last state
        R_before_o, p_before_o = odom.odom_pose(R_a.tolist(), p_a.tolist())
        R_o, p_o = odom.odom_pose(R_b.tolist(), p_b.tolist())
        # odom moves as the vehicle does: the same body step, in odom
        assert np.allclose(np.subtract(p_o, p_before_o), np.array(R_before_o) @ step_p,
                           atol=1e-9)
        R_a = R_b @ frames.euler_to_rotmat(*np.radians(rng.normal(0.0, 0.05, 3)))
        p_a = p_b + rng.normal(0.0, 0.3, 3)
        odom.jump((R_b.tolist(), p_b.tolist()), (R_a.tolist(), p_a.tolist()))
        R_o2, p_o2 = odom.odom_pose(R_a.tolist(), p_a.tolist())
        # odom -> base_link does not jump at the fused state ...
        assert np.allclose(R_o, R_o2, atol=1e-9) and np.allclose(p_o, p_o2, atol=1e-9)
        # ``odom_state`` (the IMU-rate path) says the same as ``odom_pose``
        q_o, p_s, v_s = odom.odom_state(tuple(frames.rotmat_to_quat(R_a)), p_a.tolist(),
                                        [1.0, 2.0, 3.0])
        assert np.allclose(frames.quat_to_rotmat(np.array(q_o)), R_o2, atol=1e-9)
        assert np.allclose(p_s, p_o2, atol=1e-9)
        assert np.allclose(v_s, np.array(odom.R).T @ [1.0, 2.0, 3.0], atol=1e-12)
        # ... and map -> odom composed with it is the corrected map pose.
        R, t = np.array(odom.R), np.array(odom.t)
        assert np.allclose(R @ np.array(R_o2), R_a, atol=1e-9)
        assert np.allclose(R @ np.array(p_o2) + t, p_a, atol=1e-9)
    assert odom.jumps == 2000
    assert np.allclose(np.array(odom.R) @ np.array(odom.R).T, np.eye(3), atol=1e-12)
    assert np.linalg.norm(odom.t) > 1.0  # the corrections did move odom off map


def test_without_a_jump_odom_is_map():
    odom = OdomFrame()
    R, p = pose(40.0, 3.0, [5.0, -2.0, 10.0])
    R_o, p_o = odom.odom_pose(R.tolist(), p.tolist())
    assert np.allclose(R_o, R) and np.allclose(p_o, p)
