"""vehicle_model_node: the 3-DOF vehicle model as a water-relative velocity sensor.

Subscribes ``actuators/joint_states`` (through the vehicle file's joint map), fusion_node's
``nav/odometry`` (roll and pitch for the restoring terms, the yaw rate it follows, the velocity
it starts from) and ``nav/current`` (to take that velocity through the water); publishes
``model/velocity`` — ``[u_r, v_r, 0]`` and r in the body frame, with the vehicle file's
validation error as covariance — at ``vehicle_model.rate_hz``. The computation is
``vehicle_model.VehicleModelIO``, the same object ``run --aiding model`` uses; the callbacks only
hand it messages. Diagnostics: the inputs' rates and timeouts, rejected messages, restarts,
and actuator values outside the range the model was identified over.
"""

from model_aided_nav.core.types import ERROR, OK, WARN, HealthStatus
from model_aided_nav.io import vehicle_model
from model_aided_nav.io.graph import VehicleModelNodeConfig
from model_aided_nav.nodes.common import VelocitySourceNode, seconds, spin

NAME = 'vehicle_model_node'


class VehicleModelNode(VelocitySourceNode):
    """Publishes ``model/velocity`` from the actuators and the fused state."""

    NAME, CONFIG, IO = NAME, VehicleModelNodeConfig, vehicle_model
    REQUIRED = {'actuators/joint_states', 'nav/odometry'}

    def __init__(self, **kwargs):
        self.last_out_of_range = 0
        super().__init__(**kwargs)

    def make_io(self, vehicle):
        """Build the vehicle model behind message conversion."""
        c = self.config
        self.get_logger().info(f'vehicle {vehicle.name} ({c.interfaces.vehicle})'
                               + ('' if vehicle.identification else
                                  '; not identified: run model-aided-nav identify'))
        return vehicle_model.VehicleModelIO(self.kit, vehicle, c.vehicle_model, c.interfaces)

    def timeouts(self):
        """Input timeouts, s."""
        return {**super().timeouts(), 'nav/current': self.config.ros.current_timeout_s}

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
            level, message = WARN, 'no nav/current yet: a restart would take it as zero'
        self.last_out_of_range = out_of_range
        for topic in ('actuators/joint_states', 'nav/odometry'):
            if self.monitor.timed_out(topic, now):
                level, message = ERROR, f'no {topic}'
        self.publish_status(HealthStatus(f'{NAME}: model', level, message, health), now)


NODE = VehicleModelNode
"""The node this executable runs (``nav_bringup`` builds the graph from them)."""


def main(args=None):
    """Run vehicle_model_node (``ros2 run model_aided_nav vehicle_model_node``)."""
    spin(VehicleModelNode, args)
