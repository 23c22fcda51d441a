"""fusion_node: the owner of the navigation estimate (``core.fusion.Fusion`` behind ROS).

Subscribes the IMU, pressure, fixes, compass, actuators (rudder and shaft speed drive the
model-noise switching) and the aiding switch's velocities; publishes ``nav/odometry`` and
``nav/fix`` (10 Hz), ``nav/current``, ``nav/imu_bias/*`` and ``diagnostics`` (1 Hz), stamped
with the IMU time that produced them. Every callback converts and hands the message to the
same objects ``model-aided-nav run`` uses (``Ingest``, ``Fusion``, ``NavOutputs``). Without
the aiding switch, remap its topic to the DVL:
``--ros-args -r aiding/ground_velocity:=dvl/twist``.
"""

from functools import partial
import time

from rclpy.clock import Clock
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

import msg_adapters as ad
from model_aided_nav.core.fusion import Fusion
from model_aided_nav.core.types import ERROR, HealthStatus
from model_aided_nav.io import fusion_outputs, topics, vehicle_model
from model_aided_nav.io.fusion_inputs import SENSOR_OF_NODE_TOPIC, Ingest
from model_aided_nav.io.monitor import InputMonitor
from model_aided_nav.io.ordering import ArrivalOrder
from model_aided_nav.io.graph import FusionNodeConfig
from model_aided_nav.nodes.common import TimeJumps, input_events, input_qos, seconds, spin
from model_aided_nav.nodes.parameters import declare_config, log_config, node_options

INPUT_TYPES = {'aiding/ground_velocity': topics.OUTPUTS['aiding/ground_velocity'],
               'aiding/water_velocity': topics.OUTPUTS['aiding/water_velocity']}


def velocity_timeouts(source, timeout_s):
    """Timeouts of the aiding velocity inputs while the switch's source is ``source``.

    An input the source does not use is optional, reported but never a WARN: in ``auto``
    with a good DVL the model's topic is silent by design. Before a source is known (no
    switch: the DVL remapped onto aiding/ground_velocity), the DVL is expected.
    """
    parts = {'dvl'} if source is None else set(source.split('+'))
    return {'aiding/ground_velocity': timeout_s if 'dvl' in parts else None,
            'aiding/water_velocity': timeout_s if parts & {'kinetic', 'dl'} else None}


class FusionNode(Node):
    """Mechanizes the IMU, applies every aiding measurement, publishes the estimate."""

    def __init__(self, **kwargs):
        super().__init__('fusion_node', **node_options(kwargs))
        self.config = config = declare_config(self, FusionNodeConfig, apply=self.reconfigure)
        log_config(self, config)
        ros = config.ros
        self.kit = ad.rclpy_kit()
        self.monitor = InputMonitor('fusion_node', {
            'imu/data_raw': ros.imu_timeout_s, **velocity_timeouts(None, ros.velocity_timeout_s),
            'pressure': ros.depth_timeout_s, 'fix': ros.fix_timeout_s, 'compass': None,
            'actuators/joint_states': None}, required={'imu/data_raw'})
        self._start()
        self.jumps = TimeJumps(self, self.restart)
        self.internal_errors = 0
        # nav_bringup: callbacks handed each raw IMU message, and each published output of
        # a topic as (topic, message)
        self.imu_shared_with = []
        self.outputs_shared_with = {}
        self.last_imu_take_ns = 0
        self.quiet_ns = int(max(ros.imu_timeout_s, ros.reorder_window_s) * 1e9)
        self.publishers_ = {topic: self.create_publisher(self.kit.cls(topics.OUTPUTS[topic]),
                                                         topic, ros.output_depth)
                            for topic in fusion_outputs.TOPICS}
        qos = input_qos(ros.input_reliability == 'reliable', ros.input_depth)
        for topic, sensor in SENSOR_OF_NODE_TOPIC.items():
            msgtype = INPUT_TYPES.get(topic) or topics.INPUTS[topic]
            self.create_subscription(self.kit.cls(msgtype), topic,
                                     partial(self.on_message, topic, sensor), qos,
                                     event_callbacks=input_events(self, topic, self.monitor),
                                     raw=sensor == 'imu')  # CDR bytes: imu_reader decodes
        self.create_subscription(
            self.kit.cls(topics.OUTPUTS['aiding/source']), 'aiding/source', self.on_source,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.create_timer(1.0 / ros.status_rate_hz, self.report_when_not_navigating)
        # Reception times are wall-clock, so is the timer that releases messages when the
        # inputs go quiet (a sim clock stops with the replay). It acts after ``quiet_ns``
        # without an IMU sample, so it looks five times in that: at the reorder window's
        # 50 Hz it woke the node 50 times a second for nothing while the IMU came.
        self.create_timer(max(ros.reorder_window_s, self.quiet_ns * 1e-9 / 5),
                          self.release_without_imu, clock=Clock())

    def _start(self):
        """Build the estimator, its input and output state and the reorder queue."""
        config, ros = self.config, self.config.ros
        vehicle = vehicle_model.vehicle_of(config.interfaces)
        self.fusion = Fusion(vehicle_model.fusion_config(config, vehicle))
        self.events_logged = 0
        self.ingest = Ingest(self.fusion, config, vehicle=vehicle)
        self.outputs = fusion_outputs.NavOutputs(
            self.kit, self.fusion, config.interfaces, config.interfaces.datum(),
            rates=(ros.odometry_rate_hz, ros.status_rate_hz), extra_health=(self.input_health,))
        self.order = ArrivalOrder(ros.reorder_window_s * 1e9)

    def on_source(self, msg):
        """Expect the velocity inputs the switch's source uses (``velocity_timeouts``)."""
        self.monitor.timeouts.update(velocity_timeouts(msg.data,
                                                       self.config.ros.velocity_timeout_s))

    def reconfigure(self, config):
        """Hand the filter a changed live parameter (gates, measurement noise).

        What the configuration leaves to the vehicle file comes from the file as read at
        the start: a parameter change does not read it again.
        """
        self.fusion.reconfigure(vehicle_model.fusion_config(config, self.ingest.vehicle))

    def restart(self):
        """Start afresh (``TimeJumps``): the held messages of the replay before are dropped."""
        self._start()
        self.monitor.clear()

    def on_message(self, topic, sensor, msg, info):
        """Take one input message; apply what is due in order of publication (``ordering``)."""
        if sensor == 'imu':
            for share in self.imu_shared_with:  # first: their latency does not wait on ours
                share(msg)
            self.jumps.stamp_cdr(topic, msg)  # may restart: what follows is new
        self.monitor.seen(topic, seconds(self))
        self.order.push(info['source_timestamp'], info['received_timestamp'],
                        (topic, sensor, msg))
        # Only the IMU stream advances the horizon: behind a backlog, a newer measurement is
        # taken before older IMU samples that still wait in their queue.
        if sensor == 'imu':
            self.release(info['received_timestamp'])
            self.last_imu_take_ns = time.monotonic_ns()  # after the work: a long re-run of
            # the history is not an IMU gap, and more samples may wait in the queue

    def release(self, now_ns):
        """Apply the held messages that are due at reception time ``now_ns`` (wall ns)."""
        for topic, sensor, msg in self.order.due(now_ns):
            self.apply(topic, sensor, msg)

    def release_without_imu(self):
        """While no IMU sample is taken, release by the wall clock (an IMU gap, no IMU yet).

        Only after ``imu_timeout_s``: a node that is descheduled for longer than the reorder
        window still has IMU samples in its queue, and releasing by the wall clock would put
        the measurements received after them first. Held measurements lose nothing meanwhile
        (without an IMU sample nothing is published).
        """
        if time.monotonic_ns() - self.last_imu_take_ns > self.quiet_ns:
            self.release(time.time_ns())

    def apply(self, topic, sensor, msg):
        """Hand one message to the estimator; publish what is due after an IMU step."""
        try:
            self.ingest.handle(sensor, msg)
            if self.fusion.event_count != self.events_logged:
                self.log_events()
            if sensor == 'imu':
                for name, out in self.outputs.due(self.fusion.t):
                    self.publishers_[name].publish(out)
                    for share in self.outputs_shared_with.get(name, ()):
                        share(name, out)
        except Exception as err:  # noqa: B902 - a defect must cost one message, not the node
            self.internal_errors += 1
            self.get_logger().error(f'{topic}: {type(err).__name__}: {err}',
                                    throttle_duration_sec=10.0)

    def log_events(self):
        """Log the filter's events (re-initializations, sensors lost and back) once each."""
        new = min(self.fusion.event_count - self.events_logged, len(self.fusion.events))
        logger = self.get_logger()
        self.events_logged = self.fusion.event_count
        for t, sensor, level, text in list(self.fusion.events)[len(self.fusion.events) - new:]:
            line = f'{sensor} at {t:.3f}: {text}'
            # One call site per severity: rclpy refuses a call site whose severity changes.
            if level >= ERROR:
                logger.error(line)
            elif level:
                logger.warning(line)
            else:
                logger.info(line)

    def input_health(self):
        """Arrival statistics of the inputs, and the node's own error count."""
        statuses = self.monitor.health(seconds(self)) + self.jumps.health()
        if self.internal_errors:
            statuses.append(HealthStatus('fusion_node: internal', ERROR,
                                         'messages raised an internal error',
                                         {'internal_errors': self.internal_errors}))
        return statuses

    def report_when_not_navigating(self):
        """Publish diagnostics from the timer while no IMU step drives the fusion_outputs.

        The IMU stopped, or the filter waits for what it starts from (at start-up, after a
        gap beyond ``imu.max_bridge_s``): the operator sees what it waits for.
        """
        if not self.fusion.initialized or self.monitor.timed_out('imu/data_raw', seconds(self)):
            t = self.fusion.t if self.fusion.initialized else seconds(self)
            self.publishers_['diagnostics'].publish(ad.diagnostic_array(
                self.kit, t, self.fusion.health(t) + self.input_health(), 'fusion_node'))


NODE = FusionNode
"""The node this executable runs (``nav_bringup`` builds the graph from them)."""


def main(args=None):
    """Run fusion_node (``ros2 run model_aided_nav fusion_node``)."""
    spin(FusionNode, args)
