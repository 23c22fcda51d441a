"""REP-105's odom frame: the predicted motion without the jumps of the filter's corrections.

ins_node's pose in ``map`` jumps when a fused state arrives: the filter corrected it. The
``odom`` frame carries the same motion continuously: ``odom -> base_link`` never jumps, and
``map -> odom`` = (map -> base_link) (odom -> base_link)⁻¹ changes at each jump by the jump
itself, as robot_localization's map-level filter publishes it. Poses are in the core's axes
(map and odom NED, body FRD); the adapters turn them into the outputs' as for every message.
"""

from model_aided_nav.core import frames

_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _matmul(A, B):
    return [[a[0] * B[0][j] + a[1] * B[1][j] + a[2] * B[2][j] for j in range(3)] for a in A]


def _apply(R, v):
    return [r[0] * v[0] + r[1] * v[1] + r[2] * v[2] for r in R]


def _transposed(R):
    return [list(column) for column in zip(*R, strict=True)]


def _quat_multiply(a, b):
    """Hamilton product of xyzw quaternions in floats (``frames.quat_multiply``'s)."""
    x1, y1, z1, w1 = a
    x2, y2, z2, w2 = b
    return (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)


class OdomFrame:
    """``map -> odom`` as (R, t): ``p_map = R p_odom + t``, ``R_map_b = R R_odom_b``."""

    def __init__(self):
        self.R, self.t, self.jumps = [list(r) for r in _IDENTITY], [0.0, 0.0, 0.0], 0
        self._RT, self._q_om = self.R, (0.0, 0.0, 0.0, 1.0)  # odom <- map, for ``odom_state``

    def jump(self, before, after):
        """Take a jump of the pose, ``before`` -> ``after`` ((R_n_b, p_n) each), into map -> odom.

        ``T_map_odom <- T_after T_before⁻¹ T_map_odom``: odom -> base_link stays what it was.
        """
        (R_b, p_b), (R_a, p_a) = before, after
        J = _matmul(R_a, _transposed(R_b))
        t_j = [a - b for a, b in zip(p_a, _apply(J, p_b), strict=True)]
        R = _matmul(J, self.R)
        # Through the (normalized) quaternion: thousands of products stay a rotation.
        self.R = frames.quat_to_rotmat_floats(*frames.rotmat_to_quat_floats(R))
        self.t = [a + b for a, b in zip(_apply(J, self.t), t_j, strict=True)]
        self.jumps += 1
        self._RT = _transposed(self.R)
        x, y, z, w = frames.rotmat_to_quat_floats(self._RT)
        self._q_om = (x, y, z, w)

    def odom_state(self, q_n_b, p_n, v_n):
        """Return (q_odom_b xyzw, p_odom, v_odom) of a map attitude, position and velocity.

        ``odom_pose``'s, at every IMU sample: a quaternion product and two rotations.
        """
        RT, t = self._RT, self.t
        d = (p_n[0] - t[0], p_n[1] - t[1], p_n[2] - t[2])
        return _quat_multiply(self._q_om, q_n_b), _apply(RT, d), _apply(RT, v_n)

    def odom_pose(self, R_n_b, p_n):
        """Return ``odom -> base_link`` (R_odom_b, p_odom) of a map pose (R_n_b, p_n)."""
        RT = _transposed(self.R)
        return _matmul(RT, R_n_b), _apply(RT, [p - t for p, t in zip(p_n, self.t, strict=True)])
