"""vehicle_model_node: the 3-DOF vehicle model as a water-relative velocity sensor (DESIGN §7).

Subscribes ``actuators/joint_states`` (through the vehicle file's joint map), fusion_node's
``nav/odometry`` (roll and pitch for the restoring terms, the yaw rate it follows, the velocity
it starts from) and ``nav/current`` (the Coriolis terms of eq. 7); publishes
``model/velocity`` — ``[u_r, v_r, 0]`` and r in the body frame, with the vehicle file's
validation error as covariance — at ``vehicle_model.rate_hz``. The computation is
``vehicle_io.VehicleModelIO``, the same object ``run --aiding model`` uses; the callbacks only
hand it messages. Diagnostics: the inputs' rates and timeouts, rejected messages, restarts,
and actuator values outside the range the model was identified over.
"""

from dataclasses import dataclass
from typing import Literal

from rclpy.node import Node

import msg_adapters as ad
from model_aided_nav import topics, vehicle_io
from model_aided_nav.core.config import param
from model_aided_nav.core.model_velocity import ModelVelocityConfig
from model_aided_nav.core.types import ERROR, OK, WARN, HealthStatus
from model_aided_nav.monitor import InputMonitor
from model_aided_nav.nodes.common import declare_config, input_events, input_qos, log_config, \
    seconds, spin
from model_aided_nav.settings import Interfaces

NAME = 'vehicle_model_node'


@dataclass(frozen=True, kw_only=True)
class VehicleModelRos:
    """vehicle_model_node's own parameters."""

    input_reliability: Literal['reliable', 'best_effort'] = param('reliable')
    input_depth: int = param(1000, lo=1)
    output_depth: int = param(100, lo=1)
    status_rate_hz: float = param(1.0, unit='Hz', lo=0.01, hi=100.0)
    actuator_timeout_s: float = param(1.0, unit='s', lo=0.01)
    state_timeout_s: float = param(1.0, unit='s', lo=0.01, doc='nav/odometry')
    current_timeout_s: float = param(5.0, unit='s', lo=0.01, doc='nav/current')


@dataclass(frozen=True, kw_only=True)
class VehicleModelNodeConfig:
    """The navigation YAML's ``interfaces`` (vehicle file, conventions) and ``vehicle_model``."""

    interfaces: Interfaces = param(Interfaces())
    vehicle_model: ModelVelocityConfig = param(ModelVelocityConfig())
    ros: VehicleModelRos = param(VehicleModelRos())


class VehicleModelNode(Node):
    """Publishes ``model/velocity`` from the actuators and the fused state."""

    def __init__(self, **kwargs):
        super().__init__(NAME, **kwargs)
        self.config = config = declare_config(self, VehicleModelNodeConfig)
        log_config(self, config)
        ros = config.ros
        self.kit = ad.rclpy_kit()
        vehicle = vehicle_io.vehicle_of(config.interfaces)
        self.io = vehicle_io.VehicleModelIO(self.kit, vehicle, config.vehicle_model,
                                            config.interfaces)
        self.get_logger().info(f'vehicle {vehicle.name} ({config.interfaces.vehicle})'
                               + ('' if vehicle.identification else
                                  '; not identified: run model-aided-nav identify'))
        self.errors = 0
        self.last_out_of_range = 0
        self.monitor = InputMonitor(NAME, {'actuators/joint_states': ros.actuator_timeout_s,
                                           'nav/odometry': ros.state_timeout_s,
                                           'nav/current': ros.current_timeout_s},
                                    required={'actuators/joint_states', 'nav/odometry'})
        self.velocity_pub = self.create_publisher(
            self.kit.cls(topics.OUTPUTS[vehicle_io.OUTPUT]), vehicle_io.OUTPUT, ros.output_depth)
        self.diagnostics_pub = self.create_publisher(
            self.kit.cls(topics.OUTPUTS['diagnostics']), 'diagnostics', ros.output_depth)
        qos = input_qos(ros.input_reliability == 'reliable', ros.input_depth)
        for topic in vehicle_io.INPUTS:
            kind = topics.INPUTS.get(topic) or topics.OUTPUTS[topic]
            self.create_subscription(self.kit.cls(kind), topic,
                                     lambda msg, topic=topic: self.on_input(topic, msg), qos,
                                     event_callbacks=input_events(self, topic, self.monitor))
        self.create_timer(1.0 / ros.status_rate_hz, self.publish_diagnostics)

    def on_input(self, topic, msg):
        """Hand one message to the model; publish what it releases. Never raises."""
        self.monitor.seen(topic, seconds(self))
        try:
            for velocity in self.io.handle(topic, msg):
                self.velocity_pub.publish(velocity)
        except Exception as err:  # noqa: B902 - a defect costs the message, not the node
            self.errors += 1
            self.get_logger().error(f'{topic}: {type(err).__name__}: {err}',
                                    throttle_duration_sec=10.0)

    def publish_diagnostics(self):
        """Model state, rejections, identified-range excursions, and the inputs' arrival."""
        now = seconds(self)
        health = self.io.health()
        health['internal_errors'] = self.errors
        out_of_range = health['out_of_range.propeller'] + health['out_of_range.rudder']
        level, message = OK, 'publishing'
        if not health['published']:
            level, message = WARN, 'waiting for actuators and nav/odometry'
        elif out_of_range > self.last_out_of_range:
            level, message = WARN, 'actuators outside the identified range'
        elif not health['current_known']:
            level, message = WARN, 'no nav/current yet: current taken as zero'
        self.last_out_of_range = out_of_range
        for topic in ('actuators/joint_states', 'nav/odometry'):
            if self.monitor.timed_out(topic, now):
                level, message = ERROR, f'no {topic}'
        statuses = [HealthStatus(f'{NAME}: model', level, message, health)]
        self.diagnostics_pub.publish(ad.diagnostic_array(
            self.kit, now, statuses + self.monitor.health(now)))


def main(args=None):
    """Run vehicle_model_node (``ros2 run model_aided_nav vehicle_model_node``)."""
    spin(VehicleModelNode, args)
