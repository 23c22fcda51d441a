"""ins_node: the IMU-rate output predictor (as PX4 EKF2's), in REP-105's odom frame.

Subscribes ``imu/data_raw`` and fusion_node's ``nav/odometry``, ``nav/fix`` and
``nav/imu_bias/*``; publishes ``ins/odometry`` at every IMU sample. A fused state is the pair
of ``nav/odometry`` and ``nav/fix`` with the same stamp (attitude and velocity from the first,
geodetic position from the second); on each, ``core.predictor`` restarts from it and
re-integrates its buffered IMU samples. If fused states stop, it keeps publishing a
free-inertial solution and says so in ``diagnostics``; before the first one it publishes
nothing and says it is waiting.

``ins/odometry`` is in ``odom`` (``interfaces.odom_frame``): continuous, the jumps of the
predicted pose at each fused state taken into ``map -> odom`` instead (``core.odom``), as
robot_localization's two filters publish them. ``nav/odometry`` stays the fused solution in
``map``. With tf2_msgs installed (a full ROS install) both ``map -> odom`` and
``odom -> base_link`` go on ``/tf`` at every IMU sample (``ros.publish_tf``).
"""


import numpy as np
from rclpy.node import Node

import msg_adapters as ad
from model_aided_nav.core import frames, strapdown
from model_aided_nav.core.odom import OdomFrame
from model_aided_nav.core.predictor import OutputPredictor
from model_aided_nav.core.types import ERROR, OK, WARN, HealthStatus
from model_aided_nav.io import topics
from model_aided_nav.io.fusion_inputs import imu_reader
from model_aided_nav.io.monitor import InputMonitor
from model_aided_nav.io.graph import FUSED, InsNodeConfig
from model_aided_nav.nodes.common import TimeJumps, input_events, input_qos, seconds, spin
from model_aided_nav.nodes.parameters import declare_config, log_config, node_options
from msg_adapters.common import rotated


class InsNode(Node):
    """Publishes ``ins/odometry`` at IMU rate from the latest fused state."""

    def __init__(self, subscribe=True, **kwargs):
        """``subscribe`` False: another node hands ``on_imu`` and ``on_fused`` their messages.

        nav_bringup does so from fusion_node, in its process: no DDS round trip for them.
        """
        super().__init__('ins_node', **node_options(kwargs))
        self.config = config = declare_config(self, InsNodeConfig)
        log_config(self, config)
        ros = config.ros
        self.kit = ad.rclpy_kit()
        self.convention = config.interfaces.convention()
        self.read_imu = imu_reader(config.interfaces, config.fusion.imu)
        self._start()
        self.rejected = 0
        self.monitor = InputMonitor('ins_node', {'imu/data_raw': ros.imu_timeout_s,
                                                 'nav/odometry': ros.fused_timeout_s,
                                                 'nav/fix': ros.fused_timeout_s},
                                    required={'imu/data_raw'})
        self.jumps = TimeJumps(self, self.restart)
        self.odometry_pub = self.create_publisher(
            self.kit.cls(topics.OUTPUTS['ins/odometry']), 'ins/odometry', ros.output_depth)
        self.diagnostics_pub = self.create_publisher(
            self.kit.cls(topics.OUTPUTS['diagnostics']), 'diagnostics', ros.output_depth)
        self.tf_pub = None
        if ros.publish_tf and ad.tf_available():
            self.tf_pub = self.create_publisher(self.kit.cls('tf2_msgs/msg/TFMessage'), '/tf',
                                                ros.output_depth)
        elif ros.publish_tf:
            self.get_logger().warning(
                'tf2_msgs is not in this environment: nothing on /tf (ins/odometry is in '
                f'{self.convention.odom_frame}, nav/odometry in {self.convention.world_frame})')
        self.create_timer(1.0 / ros.status_rate_hz, self.publish_diagnostics)
        if subscribe:
            self._subscribe(input_qos(ros.input_reliability == 'reliable', ros.input_depth))

    def _start(self):
        """Build the predictor, the fused state being collected and the biases."""
        self.encode_odometry = ad.OdometryEncoder(self.convention,
                                                  world_frame=self.convention.odom_frame)
        self.odom = OdomFrame()  # map -> odom: the jumps at the fused states
        ros = self.config.ros
        self.predictor = OutputPredictor(ros.buffer_s, jump_s=ros.imu_timeout_s,
                                         max_gap_s=ros.max_gap_s, rate_hz=ros.imu_rate_hz,
                                         earth_rate=self.config.fusion.imu.earth_rate)
        self.fused = {}  # stamp (ns) -> {topic: message} until odometry and fix are both in
        self.biases = {'nav/imu_bias/gyro': (0.0, 0.0, 0.0),
                       'nav/imu_bias/accel': (0.0, 0.0, 0.0)}

    def restart(self):
        """Start afresh (``TimeJumps``): waiting for a fused state of the new replay."""
        self._start()
        self.monitor.clear()

    def _subscribe(self, qos):
        self.create_subscription(
            self.kit.cls(topics.INPUTS['imu/data_raw']), 'imu/data_raw', self.on_imu, qos,
            raw=True,  # imu_reader decodes the CDR
            event_callbacks=input_events(self, 'imu/data_raw', self.monitor))
        for topic in FUSED:
            self.create_subscription(
                self.kit.cls(topics.OUTPUTS[topic]), topic,
                lambda msg, topic=topic: self.on_fused(topic, msg), qos,
                event_callbacks=input_events(self, topic, self.monitor)
                if topic in self.monitor.timeouts else None)

    def on_imu(self, msg):
        """Advance with one IMU sample and publish ``ins/odometry`` stamped with it."""
        self.monitor.seen('imu/data_raw', seconds(self))
        self.guarded('imu/data_raw', self._imu, msg)

    def _imu(self, msg):
        sample = self.read_imu(msg)
        self.jumps.stamp('imu/data_raw', sample.t)  # may restart: the predictor is new
        superseded = self.predictor.superseded
        advanced = self.predictor.imu(sample.t, (*sample.omega_ib_b.tolist(),
                                                 *sample.f_ib_b.tolist()))
        # A sample at or before the latest fused state is inside it: nothing new to publish.
        if advanced and self.predictor.ready and self.predictor.t == sample.t:
            self.odometry_pub.publish(self.odometry())
        elif self.predictor.superseded != superseded:
            # This node fell behind fusion_node (a loaded computer): say so at once, since
            # these samples get no ins/odometry of their own.
            self.publish_diagnostics()

    def on_fused(self, topic, msg):
        """Collect a fused state; restart the predictor once odometry and fix agree in stamp."""
        if topic in self.monitor.timeouts:
            self.monitor.seen(topic, seconds(self))
        self.guarded(topic, self._fused, topic, msg)

    def _fused(self, topic, msg):
        if topic in self.biases:
            self.biases[topic] = ad.vector_from_vector3_stamped(msg, self.convention.R_body)[1]
            return
        stamp = ad.stamp_to_ns(msg.header.stamp)
        parts = self.fused.setdefault(stamp, {})
        parts[topic] = msg
        if len(parts) < 2:
            return
        del self.fused[stamp]
        for old in [s for s in self.fused if s < stamp]:
            del self.fused[old]  # a partner that never came
        nav = ad.nav_solution_from_odometry(parts['nav/odometry'], self.convention.name)
        fix = ad.fix_from_navsat(parts['nav/fix'])
        before = self._pose() if self.predictor.ready else None
        self.predictor.reset(nav.t, strapdown.NavState.from_arrays(
            fix.lat, fix.lon, fix.h, nav.v_eb_n, nav.q_n_b), self.biases['nav/imu_bias/gyro'],
            self.biases['nav/imu_bias/accel'], nav.p_n)
        if before is not None:
            self.odom.jump(before, self._pose())
        R_om = np.array(self.odom.R).T  # map axes into odom's
        self.encode_odometry.hold(rotated(np.kron(np.eye(2), R_om), nav.P_pose),
                                  rotated(R_om, nav.P_v_n), nav.P_omega_b)

    def _pose(self):
        """Return the predictor's map pose: (R_n_b, p_n) as nested floats."""
        nav = self.predictor.nav
        return frames.quat_to_rotmat_floats(nav.qx, nav.qy, nav.qz, nav.qw), \
            self.predictor.p_map_n()

    def guarded(self, topic, handler, *args):
        """Run a callback body; a bad message or a defect costs that message, not the node."""
        try:
            handler(*args)
        except ad.MessageError:
            self.rejected += 1
        except Exception as err:  # noqa: B902
            self.rejected += 1
            self.get_logger().error(f'{topic}: {type(err).__name__}: {err}',
                                    throttle_duration_sec=10.0)

    def odometry(self):
        """Return ``ins/odometry`` (CDR bytes, in odom) with the last fused covariance.

        Also publishes ``/tf`` when it can.
        """
        p, nav = self.predictor, self.predictor.nav
        (qx, qy, qz, qw), p_o, (vn, ve, vd) = self.odom.odom_state(
            (nav.qx, nav.qy, nav.qz, nav.qw), p.p_map_n(), (nav.vn, nav.ve, nav.vd))
        in_odom = strapdown.NavState(nav.lat, nav.lon, nav.h, vn, ve, vd, qx, qy, qz, qw)
        if self.tf_pub is not None:
            self.tf_pub.publish(ad.tf_message(self.kit, (
                ad.map_to_odom(self.kit, p.t, self.odom.R, self.odom.t, self.convention),
                ad.odom_to_base(self.kit, p.t, frames.quat_to_rotmat_floats(qx, qy, qz, qw),
                                p_o, self.convention))))
        return self.encode_odometry.encode(p.t, p_o, in_odom, p.omega_eb_b())

    def publish_diagnostics(self):
        """Predictor state (fused / free-inertial / waiting) and the inputs' arrival."""
        now = seconds(self)
        free = self.predictor.free_inertial_s()
        if free is None:
            status = HealthStatus('ins_node: predictor', WARN, 'waiting for a fused state',
                                  {'dropped_after_gap': self.predictor.dropped})
        else:
            timeout = self.config.ros.fused_timeout_s
            level, message = (OK, 'following fusion') if free <= timeout else \
                (WARN, 'free-inertial: no fused state')  # for how long: free_inertial_s
            status = HealthStatus('ins_node: predictor', level, message, {
                'free_inertial_s': free, 'imu_rejected': self.predictor.rejected,
                'imu_superseded': self.predictor.superseded,
                'messages_rejected': self.rejected})
        statuses = [status] + self.monitor.health(now) + self.jumps.health()
        if self.monitor.timed_out('imu/data_raw', now):
            statuses[0] = HealthStatus('ins_node: predictor', ERROR, 'no IMU', status.values)
        self.diagnostics_pub.publish(ad.diagnostic_array(self.kit, now, statuses, 'ins_node'))


NODE = InsNode
"""The node this executable runs (``nav_bringup`` builds the graph from them)."""


def main(args=None):
    """Run ins_node (``ros2 run model_aided_nav ins_node``)."""
    spin(InsNode, args)
