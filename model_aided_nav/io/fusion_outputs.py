"""fusion_node's output messages, built once for the node and for the offline pipeline.

``NavOutputs(kit, fusion, interfaces)`` is asked after every IMU step which messages are due:
``nav/odometry`` and ``nav/fix`` at the fast rate, ``nav/current``, ``nav/imu_bias/*`` and
``diagnostics`` at the slow one, all stamped with the IMU time that produced them. The node
publishes the pairs; ``run`` writes them to a bag, so both produce the same stream.
"""

import msg_adapters as ad
from model_aided_nav.core import earth
from model_aided_nav.core.types import FixSample, VelocitySample
from model_aided_nav.io import topics

FAST_TOPICS = ('nav/odometry', 'nav/fix')
SLOW_TOPICS = ('nav/current', 'nav/imu_bias/gyro', 'nav/imu_bias/accel', 'diagnostics')
TOPICS = FAST_TOPICS + SLOW_TOPICS


class NavOutputs:
    """Due output messages of a ``Fusion`` at ``rates`` = (fast, slow) in Hz."""

    def __init__(self, kit, fusion, interfaces, datum=None, rates=(10.0, 1.0), extra_health=(),
                 offline=False):
        """Set up; ``offline``: ``run``'s outputs.

        Then ``nav/odometry`` is the CDR bytes of its message (``OdometryEncoder``: written as
        they are, and read so by the model sources), and with each comes a ``/tf`` message,
        map -> base_link (offline there is no odom frame; the nodes' ``/tf`` is ins_node's,
        map -> odom -> base_link).
        """
        self.kit, self.fusion, self.datum = kit, fusion, datum
        self.convention = interfaces.convention()
        self.encoder = ad.OdometryEncoder(self.convention) if offline else None
        self.periods = (1.0 / rates[0], 1.0 / rates[1])
        self.next = [None, None]
        self.extra_health = extra_health

    def due(self, t):
        """``[(topic, message)]`` due at fusion time ``t`` (s); [] before initialization."""
        f = self.fusion
        if not f.initialized:
            return []
        if self.datum is None:  # the map origin is the first fused position
            s = f.nominal.nav
            self.datum = earth.Datum(s.lat, s.lon, s.h)
        out = []
        if self._due(0, t):
            out += self.fast(t)
        if self._due(1, t):
            out += self.slow(t)
        return out

    def _due(self, which, t):
        if self.next[which] is not None and t < self.next[which]:
            return False
        period = self.periods[which]
        following = (self.next[which] or t) + period
        # After an IMU gap, restart the grid rather than publish at every sample to catch up.
        self.next[which] = following if following > t else t + period
        return True

    def fast(self, t):
        """Build the odometry and geodetic fix messages of the estimate."""
        kit, f, conv = self.kit, self.fusion, self.convention
        base = lat, lon, h, _, pose = f.base_link()
        solution = f.solution(self.datum, base)
        fix = ad.fix_to_navsat(kit, FixSample(t=t, lat=lat, lon=lon, h=h, cov_ned=pose[:3, :3]),
                               conv.body_frame)
        if self.encoder is None:
            return [('nav/odometry', ad.nav_solution_to_odometry(kit, solution, conv)),
                    ('nav/fix', fix)]
        odometry, position, q = self.encoder.with_pose(solution)
        transform = ad.transform(kit, ad.sec_to_ns(solution.t), conv.world_frame,
                                 conv.body_frame, position, q)  # map -> base_link
        return [('nav/odometry', odometry), ('nav/fix', fix),
                (topics.TF[0], ad.tf_message(kit, [transform]))]

    def slow(self, t):
        """Build the current, IMU bias and diagnostics messages."""
        kit, f, conv = self.kit, self.fusion, self.convention
        c, P_c = f.current()
        b_g, b_a = f.biases()
        health = f.health(t) + [status for source in self.extra_health for status in source()]
        return [
            ('nav/current', ad.velocity_to_twist(kit, VelocitySample(t=t, v=c, cov_v=P_c),
                                                 conv.world_frame, conv.name, axes='world')),
            ('nav/imu_bias/gyro', ad.vector_to_vector3_stamped(kit, t, b_g, conv.body_frame,
                                                               conv.R_body)),
            ('nav/imu_bias/accel', ad.vector_to_vector3_stamped(kit, t, b_a, conv.body_frame,
                                                                conv.R_body)),
            ('diagnostics', ad.diagnostic_array(kit, t, health, 'fusion_node')),
        ]
