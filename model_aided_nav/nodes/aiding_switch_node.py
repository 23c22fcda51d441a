"""aiding_switch_node: which velocity fusion_node is given, DVL or a model (``core.switch``).

Subscribes ``dvl/twist`` and the model source's topic (``model/velocity`` for
``switch.model_source: kinetic``, ``dl/velocity`` for ``dl``); republishes the selected
messages unchanged on ``aiding/ground_velocity`` (DVL) and ``aiding/water_velocity``
(model), and ``aiding/source`` (transient local, so a late subscriber still learns it) each
time the choice changes. The decisions are ``aiding_switch.SwitchIO``'s, the same object
``model-aided-nav run --aiding MODE`` uses. Diagnostics: the source, whether the DVL is
trusted, forwarded and dropped counts, and the inputs' arrival.
"""

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

import msg_adapters as ad
from model_aided_nav.core.config import ConfigError
from model_aided_nav.core.types import ERROR, OK, WARN, HealthStatus
from model_aided_nav.io import aiding_switch, topics
from model_aided_nav.io.monitor import InputMonitor
from model_aided_nav.io.graph import SwitchNodeConfig, model_topic_of
from model_aided_nav.nodes.common import TimeJumps, input_events, input_qos, seconds, spin
from model_aided_nav.nodes.parameters import declare_config, log_config, node_options

NAME = 'aiding_switch_node'


class AidingSwitchNode(Node):
    """Forwards the DVL and the model source as the switch selects them."""

    def __init__(self, **kwargs):
        super().__init__(NAME, **node_options(kwargs))
        self.config = config = declare_config(self, SwitchNodeConfig, apply=self.reconfigure,
                                              check=self.can_take)
        log_config(self, config)
        ros = config.ros
        self.kit = ad.rclpy_kit()
        self.io = aiding_switch.SwitchIO(self.kit, config.switch, config.interfaces)
        self.errors = 0
        model_topic = model_topic_of(config.switch)
        self.inputs = ['dvl/twist', model_topic]
        self.monitor = InputMonitor(NAME, {'dvl/twist': ros.dvl_timeout_s,
                                           model_topic: ros.model_timeout_s})
        self.jumps = TimeJumps(self, self.restart)
        kind = topics.OUTPUTS[aiding_switch.GROUND]
        self.publishers_ = {
            name: self.create_publisher(self.kit.cls(kind), name, ros.output_depth)
            for name in (aiding_switch.GROUND, aiding_switch.WATER)}
        self.publishers_[aiding_switch.SOURCE] = self.create_publisher(
            self.kit.cls(topics.OUTPUTS[aiding_switch.SOURCE]), aiding_switch.SOURCE,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.diagnostics_pub = self.create_publisher(
            self.kit.cls(topics.OUTPUTS['diagnostics']), 'diagnostics', ros.output_depth)
        qos = input_qos(ros.input_reliability == 'reliable', ros.input_depth)
        for topic in self.inputs:
            kind = topics.INPUTS.get(topic) or topics.OUTPUTS[topic]
            self.create_subscription(self.kit.cls(kind), topic,
                                     lambda msg, topic=topic: self.on_input(topic, msg), qos,
                                     event_callbacks=input_events(self, topic, self.monitor))
        self.create_timer(1.0 / ros.status_rate_hz, self.publish_diagnostics)

    def can_take(self, config):
        """Refuse a live mode whose model source is not the one this node subscribes."""
        if model_topic_of(config.switch) != self.inputs[1]:
            raise ConfigError(f'switch.mode: {config.switch.mode} needs '
                              f'{model_topic_of(config.switch)}, and this node subscribes '
                              f'{self.inputs[1]} (switch.model_source is read at start)')

    def reconfigure(self, config):
        """Route the next sample by a changed live parameter (mode, thresholds)."""
        self.io.reconfigure(config.switch)

    def restart(self):
        """Start afresh (``TimeJumps``): no source until the new replay's first input."""
        self.io = aiding_switch.SwitchIO(self.kit, self.config.switch, self.config.interfaces)
        self.monitor.clear()

    def on_input(self, topic, msg):
        """Route one message; publish what the switch selects. Never raises."""
        now = seconds(self)
        self.monitor.seen(topic, now)
        try:
            self.jumps.stamp(topic, ad.stamp_to_sec(msg.header.stamp))
            # On sim time before the first /clock the clock reads 0: arrival unknown.
            for name, out in self.io.handle(topic, msg, now if now > 0.0 else None):
                self.publishers_[name].publish(out)
                if name == aiding_switch.SOURCE:
                    self.get_logger().info(f'aiding source: {out.data}')
        except Exception as err:  # noqa: B902 - a defect costs the message, not the node
            self.errors += 1
            self.get_logger().error(f'{topic}: {type(err).__name__}: {err}',
                                    throttle_duration_sec=10.0)

    def publish_diagnostics(self):
        """Source, DVL trust, counts, and the inputs' arrival."""
        now = seconds(self)
        core = self.io.core
        values = {**core.counts, 'source': core.source or 'none',
                  'dvl_trusted': core.dvl_trusted(now), 'mode': core.config.mode,
                  'invalid': sum(self.io.invalid.values()), 'internal_errors': self.errors}
        if core.source is None:
            level, message = WARN, 'no input yet'
        elif core.source == 'none' and core.config.mode != 'none':
            level, message = ERROR, 'no velocity aiding available'
        else:
            level, message = OK, f'aiding source: {core.source}'
        statuses = [HealthStatus(f'{NAME}: switch', level, message, values)]
        self.diagnostics_pub.publish(ad.diagnostic_array(
            self.kit, now, statuses + self.monitor.health(now) + self.jumps.health(), NAME))


NODE = AidingSwitchNode
"""The node this executable runs (``nav_bringup`` builds the graph from them)."""


def main(args=None):
    """Run aiding_switch_node (``ros2 run model_aided_nav aiding_switch_node``)."""
    spin(AidingSwitchNode, args)
