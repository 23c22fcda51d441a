"""surge_estimator_node: the learned surge network as a water-relative velocity sensor.

Subscribes ``actuators/joint_states`` (through the vehicle file's joint map: every fin angle and
shaft speed the network was trained on) and fusion_node's ``nav/odometry`` (pitch and the
bias-corrected body rates); puts them on the network's grid (1 Hz by default, the network's
own rate), runs the numpy forward pass over the last ``window`` samples and publishes
``dl/velocity`` — ``[u, 0, 0]`` in the body frame, the surge variance from the network's
validation error, sway and heave with ``surge_estimator.sigma_sway_heave_m_s`` (the DL
paper's Assumption 1). The computation is ``surge_estimator.SurgeIO``, the same object
``run --aiding dl`` uses. Diagnostics: the inputs' rates and timeouts, unreadable messages,
grid rows that could not be formed (and why), and features outside the training range.
"""

from model_aided_nav.core.types import ERROR, OK, WARN, HealthStatus
from model_aided_nav.io import surge_estimator
from model_aided_nav.io.graph import SurgeEstimatorNodeConfig
from model_aided_nav.nodes.common import VelocitySourceNode, seconds, spin

NAME = 'surge_estimator_node'


class SurgeEstimatorNode(VelocitySourceNode):
    """Publishes ``dl/velocity`` from the actuators and the fused state."""

    NAME, CONFIG, IO = NAME, SurgeEstimatorNodeConfig, surge_estimator
    REQUIRED = set(surge_estimator.INPUTS)

    def __init__(self, **kwargs):
        self.last_out_of_range = 0
        super().__init__(**kwargs)

    def make_io(self, vehicle):
        """Build the network behind message conversion (``SurgeNetError`` if it does not fit)."""
        c = self.config
        io = surge_estimator.SurgeIO(self.kit, vehicle, c.surge_estimator, c.interfaces)
        meta = io.net.metadata
        self.get_logger().info(
            f'surge network {io.path}: {meta["arch"]}, {meta["rate_hz"]:g} Hz, window '
            f'{meta["window"]}, validation MAE {meta["validation"]["mae_m_s"]:.4f} m/s, '
            f'trained on {", ".join(meta["training"]["bags"])}')
        return io

    def publish_diagnostics(self):
        """Estimator state, rejected rows, features outside the training range, input arrival."""
        now = seconds(self)
        health = self.io.health()
        health['internal_errors'] = self.errors
        level, message = OK, 'publishing'
        if not health['published']:
            level, message = WARN, 'filling the window: waiting for actuators and nav/odometry'
        elif health['rows.out_of_range'] > self.last_out_of_range:
            level, message = WARN, 'inputs outside the training range'
        self.last_out_of_range = health['rows.out_of_range']
        for topic in surge_estimator.INPUTS:
            if self.monitor.timed_out(topic, now):
                level, message = ERROR, f'no {topic}'
        self.publish_status(HealthStatus(f'{NAME}: network', level, message, health), now)


NODE = SurgeEstimatorNode
"""The node this executable runs (``nav_bringup`` builds the graph from them)."""


def main(args=None):
    """Run surge_estimator_node (``ros2 run model_aided_nav surge_estimator_node``)."""
    spin(SurgeEstimatorNode, args)
