import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from model_aided_nav.core import frames

RNG = np.random.default_rng(20261213)


def random_quats(n):
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_quat_to_rotmat_matches_scipy():
    q = random_quats(200)
    np.testing.assert_allclose(frames.quat_to_rotmat(q), Rotation.from_quat(q).as_matrix(),
                               atol=1e-14)


def test_rotmat_to_quat_round_trip_including_half_turns():
    q = random_quats(200)
    half_turns = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
                           [0.7071067811865476, 0.7071067811865476, 0.0, 1e-9]])
    q = frames.quat_normalize(np.vstack([q, half_turns]))
    back = frames.rotmat_to_quat(frames.quat_to_rotmat(q))
    # Same rotation; the canonical sign (w >= 0) may flip a w == 0 quaternion.
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-13)
    np.testing.assert_allclose(frames.quat_to_rotmat(back), frames.quat_to_rotmat(q),
                               atol=1e-14)
    assert np.all(back[:, 3] >= 0.0)


def test_euler_is_zyx_like_scipy():
    roll, pitch, yaw = RNG.uniform(-np.pi, np.pi, 50), RNG.uniform(-1.5, 1.5, 50), \
        RNG.uniform(-np.pi, np.pi, 50)
    expected = Rotation.from_euler('ZYX', np.column_stack([yaw, pitch, roll])).as_matrix()
    R = frames.euler_to_rotmat(roll, pitch, yaw)
    np.testing.assert_allclose(R, expected, atol=1e-14)
    back = frames.rotmat_to_euler(R)
    np.testing.assert_allclose(np.column_stack(back), np.column_stack([roll, pitch, yaw]),
                               atol=1e-12)


def test_euler_at_gimbal_lock_keeps_the_rotation():
    R = frames.euler_to_rotmat(0.3, np.pi / 2, 1.0)
    roll, pitch, yaw = frames.rotmat_to_euler(R)
    assert roll == 0.0
    np.testing.assert_allclose(frames.euler_to_rotmat(roll, pitch, yaw), R, atol=1e-7)


def test_roll_and_pitch_in_floats_are_the_array_paths_to_the_bit():
    rng = np.random.default_rng(5)
    quats = [*rng.normal(size=(500, 4)), frames.euler_to_quat(0.3, math.pi / 2, 1.0),
             frames.euler_to_quat(-0.2, -math.pi / 2, 0.0), (0.0, 0.0, 0.0, 1.0)]
    for q in quats:
        roll, pitch, _ = frames.quat_to_euler(q)
        assert frames.roll_pitch_floats(*np.asarray(q, dtype=float).tolist()) == \
            (float(roll), float(pitch))


def test_quat_multiply_composes_like_matrices():
    q1, q2 = random_quats(20), random_quats(20)
    np.testing.assert_allclose(frames.quat_to_rotmat(frames.quat_multiply(q1, q2)),
                               frames.quat_to_rotmat(q1) @ frames.quat_to_rotmat(q2),
                               atol=1e-14)
    identity = frames.quat_multiply(q1, frames.quat_conjugate(q1))
    np.testing.assert_allclose(np.abs(identity[:, 3]), 1.0, atol=1e-14)


def test_rotvec_matches_scipy_and_is_exact_near_zero():
    axis = RNG.normal(size=(100, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = RNG.uniform(0.0, np.pi - 1e-6, (100, 1)) * np.array(
        [[1.0], [1e-3], [1e-8], [1e-12]]).repeat(25, 0)
    phi = axis * angle
    np.testing.assert_allclose(frames.rotvec_to_quat(phi) * np.sign(
        frames.rotvec_to_quat(phi)[:, 3:4]), Rotation.from_rotvec(phi).as_quat(canonical=True),
        atol=1e-15)
    np.testing.assert_allclose(frames.quat_to_rotvec(frames.rotvec_to_quat(phi)), phi,
                               rtol=1e-10, atol=1e-18)
    np.testing.assert_allclose(frames.rotvec_to_rotmat(phi), Rotation.from_rotvec(phi)
                               .as_matrix(), atol=1e-14)


def test_skew_is_the_cross_product():
    v, w = RNG.normal(size=(10, 3)), RNG.normal(size=(10, 3))
    np.testing.assert_allclose(np.einsum('nij,nj->ni', frames.skew(v), w), np.cross(v, w),
                               atol=1e-15)


@pytest.mark.parametrize('R', [frames.R_ENU_NED, frames.R_FLU_FRD])
def test_convention_flips_are_proper_involutions(R):
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_array_equal(R @ R, np.eye(3))


def test_ned_enu_flips_map_the_named_axes():
    north, east, down = np.eye(3)
    np.testing.assert_array_equal(frames.R_ENU_NED @ north, [0.0, 1.0, 0.0])
    np.testing.assert_array_equal(frames.R_ENU_NED @ east, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(frames.R_ENU_NED @ down, [0.0, 0.0, -1.0])
    # A vehicle facing east: NED yaw 90°, ENU yaw 0.
    R_enu_flu = frames.attitude_ned_to_enu(frames.euler_to_rotmat(0.0, 0.0, np.pi / 2))
    np.testing.assert_allclose(R_enu_flu, np.eye(3), atol=1e-15)


@pytest.mark.parametrize('call, name', [
    (lambda: frames.skew([1.0, 2.0]), 'v'),
    (lambda: frames.quat_to_rotmat(np.zeros(3)), 'q'),
    (lambda: frames.rotmat_to_quat(np.eye(4)), 'R'),
    (lambda: frames.rotvec_to_quat([[1.0, 2.0]]), 'phi'),
])
def test_bad_shapes_name_the_argument(call, name):
    with pytest.raises(ValueError, match=f'^{name} must have shape'):
        call()


def test_zero_quaternion_is_rejected():
    with pytest.raises(ValueError, match='non-zero'):
        frames.quat_normalize([0.0, 0.0, 0.0, 0.0])


def test_single_items_give_the_same_bits_as_stacks():
    # One quaternion or matrix takes a float path (message adapters); a stack the numpy one.
    rng = np.random.default_rng(7)
    q = rng.normal(size=(200, 4))
    q[:50, 3] = 0.0  # half turns: Shepperd picks x, y or z
    R = frames.quat_to_rotmat(q)
    assert all(np.array_equal(frames.quat_normalize(q[i]), frames.quat_normalize(q)[i])
               for i in range(len(q)))
    assert all(np.array_equal(frames.quat_to_rotmat(q[i]), R[i]) for i in range(len(q)))
    stacked = frames.rotmat_to_quat(R)
    assert all(np.array_equal(frames.rotmat_to_quat(R[i]), stacked[i]) for i in range(len(q)))
    with pytest.raises(ValueError, match='finite and non-zero'):
        frames.quat_to_rotmat([0.0, 0.0, 0.0, 0.0])
