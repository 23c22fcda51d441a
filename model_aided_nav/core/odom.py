"""REP-105's odom frame: the predicted motion without the jumps of the filter's corrections.

ins_node's pose in ``map`` jumps when a fused state arrives: the filter corrected it. The
``odom`` frame carries the same motion continuously: ``odom -> base_link`` never jumps, and
``map -> odom`` = (map -> base_link) (odom -> base_link)⁻¹ changes at each jump by the jump
itself, as robot_localization's map-level filter publishes it. Poses are in the core's axes
(map and odom NED, body FRD); the adapters turn them into the outputs' as for every message.
"""

from model_aided_nav.core.frames import apply_floats as _apply, matmul_floats as _matmul, \
    quat_multiply_floats, quat_to_rotmat_floats, rotmat_to_quat_floats, \
    transposed_floats as _transposed


class OdomFrame:
    """``map -> odom`` as (R, t): ``p_map = R p_odom + t``, ``R_map_b = R R_odom_b``."""

    def __init__(self):
        self.R, self.t, self.jumps = quat_to_rotmat_floats(0.0, 0.0, 0.0, 1.0), [0.0] * 3, 0
        self._RT, self._q_om = self.R, (0.0, 0.0, 0.0, 1.0)  # odom <- map (Rᵀ, its quaternion)

    def jump(self, before, after):
        """Take a jump of the pose, ``before`` -> ``after`` ((R_n_b, p_n) each), into map -> odom.

        ``T_map_odom <- T_after T_before⁻¹ T_map_odom``: odom -> base_link stays what it was.
        """
        (R_b, p_b), (R_a, p_a) = before, after
        J = _matmul(R_a, _transposed(R_b))
        t_j = [a - b for a, b in zip(p_a, _apply(J, p_b), strict=True)]
        # Through the (normalized) quaternion: thousands of products stay a rotation.
        x, y, z, w = rotmat_to_quat_floats(_matmul(J, self.R))
        self.R = quat_to_rotmat_floats(x, y, z, w)
        self.t = [a + b for a, b in zip(_apply(J, self.t), t_j, strict=True)]
        self.jumps += 1
        self._RT, self._q_om = _transposed(self.R), (-x, -y, -z, w)

    def odom_state(self, q_n_b, p_n, v_n):
        """Return (q_odom_b xyzw, p_odom, v_odom) of a map attitude, position and velocity.

        ``odom_pose``'s, at every IMU sample: a quaternion product and two rotations.
        """
        RT, t = self._RT, self.t
        d = (p_n[0] - t[0], p_n[1] - t[1], p_n[2] - t[2])
        return quat_multiply_floats(self._q_om, q_n_b), _apply(RT, d), _apply(RT, v_n)

    def odom_pose(self, R_n_b, p_n):
        """Return ``odom -> base_link`` (R_odom_b, p_odom) of a map pose (R_n_b, p_n)."""
        RT = self._RT
        return _matmul(RT, R_n_b), _apply(RT, [p - t for p, t in zip(p_n, self.t, strict=True)])
