"""What every node shares: its ``ros`` parameters, input QoS, restarts, and its ``main``.

The parameters themselves (config dataclasses as ROS parameters, the graph's parameter file)
are ``nodes.parameters``.
"""

import faulthandler
import os
import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.clock import JumpThreshold
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

import msg_adapters as ad
from model_aided_nav.core.config import ConfigError
from model_aided_nav.core.stamps import BackSteps
from model_aided_nav.core.types import OK, HealthStatus
from model_aided_nav.io import topics, vehicle_model
from model_aided_nav.io.graph import JUMP_BACK_S
from model_aided_nav.io.monitor import InputMonitor
from model_aided_nav.nodes.executor import LeanExecutor
from model_aided_nav.nodes.parameters import declare_config, log_config, node_options, \
    rcl_arguments
from msg_adapters import cdr

STEP_CONFIRM_S = 5.0  # ... the stamps, once they ran on behind for this long (``TimeJumps``)


def input_qos(reliable=True, depth=1000):
    """QoS of a sensor input: reliable with a deep queue, so a replay is not dropped."""
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT)


def input_events(node, topic, monitor):
    """Event callbacks of an input: count lost messages, say how to fix incompatible QoS."""
    def incompatible(status):
        node.get_logger().error(
            f'{topic}: incompatible QoS with a publisher (policy {status.last_policy_kind}); '
            'a best-effort driver needs the parameter ros.input_reliability: best_effort')

    def message_lost(status):
        monitor.loss(topic, status.total_count_change)
    return SubscriptionEventCallbacks(incompatible_qos=incompatible, message_lost=message_lost)


class TimeJumps:
    """Start a node afresh when its time steps back: a replay started again, a clock set back.

    Every node rejects what is stamped at or before what it has already taken (the IMU, the
    actuators, the fused states), so a bag replayed a second time into running nodes gave
    nothing until its stamps passed the first replay's end. ``restart`` (the node rebuilds
    its estimator and bookkeeping from its configuration, as at start) is called, logged and
    counted in ``health`` when

    - under ``use_sim_time``, ``/clock`` steps back by more than ``JUMP_BACK_S``;
    - the stamps of a main input the node hands to ``stamp`` (the IMU, the actuators, the
      velocities) step back by more than ``JUMP_BACK_S`` and run on from there for
      ``STEP_CONFIRM_S`` (``core.stamps.BackSteps``): a replay without ``/clock``, a
      vehicle's clock set back. A shorter run behind is a glitch, rejected as stale.

    ``ros.restart_on_time_jump: false`` keeps the old behaviour.
    """

    def __init__(self, node, restart):
        self.node, self.restart = node, restart
        self.count, self.last_step_s, self.reason = 0, None, None
        self.enabled = node.config.ros.restart_on_time_jump
        self._steps = {}  # main input -> BackSteps
        self._handle = node.get_clock().create_jump_callback(JumpThreshold(
            min_forward=None, min_backward=Duration(nanoseconds=-int(JUMP_BACK_S * 1e9)),
            on_clock_change=False), post_callback=self._jumped) if self.enabled else None

    def _jumped(self, jump):
        """Restart (in the ``/clock`` callback)."""
        self._restart('sim time', -jump.delta.nanoseconds * 1e-9)

    def stamp(self, topic, t):
        """Watch a main input's stamp ``t`` (s); True if the node restarted on it."""
        if not self.enabled:
            return False
        steps = self._steps.get(topic)
        if steps is None:
            steps = self._steps[topic] = BackSteps(JUMP_BACK_S, STEP_CONFIRM_S)
        if not steps.push(t):
            return False
        self._restart(f'{topic} stamps', steps.last_step_s)
        return True

    def stamp_cdr(self, topic, raw):
        """``stamp`` of a serialized message that begins with a header; bad bytes: False."""
        try:
            _, sec, nanosec, _ = cdr.read_header(raw)
        except ValueError:
            return False  # the message's reader rejects and counts it
        return self.stamp(topic, sec + nanosec * 1e-9)

    def _restart(self, what, step_s):
        """Restart, log and count it; a failing restart is logged, not raised."""
        self.count += 1
        self.last_step_s, self.reason = step_s, f'{what} stepped back'
        for steps in self._steps.values():  # every input starts anew with the node
            steps.reset()
        self.node.get_logger().warning(
            f'{what} stepped back {step_s:.1f} s (a replay restarted, a clock set back): '
            'starting afresh')
        try:
            self.restart()
        except Exception as err:  # noqa: B902 - in a callback: log, keep the node
            self.node.get_logger().error(f'restart: {type(err).__name__}: {err}')

    def health(self):
        """Return a status once the node has restarted (none before)."""
        if not self.count:
            return []
        return [HealthStatus(f'{self.node.get_name()}: time', OK, f'restarted: {self.reason}',
                             {'restarts': self.count, 'last_step_back_s': self.last_step_s})]


class VelocitySourceNode(Node):
    """Base of the model-source nodes (vehicle_model_node, surge_estimator_node).

    One ``*_io`` object behind a subscription per input, its velocity output and diagnostics.
    A subclass sets ``NAME``, ``CONFIG`` (a config class with ``interfaces`` and a ``ros``
    that is a ``VelocitySourceRos``) and ``IO`` (the module: ``INPUTS``, ``OUTPUT``), and
    defines ``make_io(vehicle)``, ``REQUIRED`` and ``publish_diagnostics()``; it extends
    ``timeouts()`` (input → s) for inputs beyond the actuators and ``nav/odometry``.
    """

    def __init__(self, **kwargs):
        super().__init__(self.NAME, **node_options(kwargs))
        self.config = config = declare_config(self, self.CONFIG)
        log_config(self, config)
        ros = config.ros
        self.kit = ad.rclpy_kit()
        self.vehicle = vehicle_model.vehicle_of(config.interfaces)
        self.io = self.make_io(self.vehicle)
        self.errors = 0
        self.monitor = InputMonitor(self.NAME, self.timeouts(), required=self.REQUIRED)
        self.jumps = TimeJumps(self, self.restart)
        self.velocity_pub = self.create_publisher(
            self.kit.cls(topics.OUTPUTS[self.IO.OUTPUT]), self.IO.OUTPUT, ros.output_depth)
        self.diagnostics_pub = self.create_publisher(
            self.kit.cls(topics.OUTPUTS['diagnostics']), 'diagnostics', ros.output_depth)
        qos = input_qos(ros.input_reliability == 'reliable', ros.input_depth)
        for topic in self.IO.INPUTS:
            kind = topics.INPUTS.get(topic) or topics.OUTPUTS[topic]
            self.create_subscription(self.kit.cls(kind), topic,
                                     lambda msg, topic=topic: self.on_input(topic, msg), qos,
                                     event_callbacks=input_events(self, topic, self.monitor))
        self.create_timer(1.0 / ros.status_rate_hz, self.publish_diagnostics)

    def restart(self):
        """Start afresh (``TimeJumps``): a new IO object, the inputs' arrivals forgotten."""
        self.io = self.make_io(self.vehicle)
        self.monitor.clear()

    def timeouts(self):
        """Input timeouts, s."""
        ros = self.config.ros
        return {'actuators/joint_states': ros.actuator_timeout_s,
                'nav/odometry': ros.state_timeout_s}

    def on_input(self, topic, msg):
        """Hand one message to the IO object; publish what it releases. Never raises."""
        self.monitor.seen(topic, seconds(self))
        try:
            if topic == 'actuators/joint_states':
                self.jumps.stamp(topic, ad.stamp_to_sec(msg.header.stamp))
            for velocity in self.io.handle(topic, msg):
                self.velocity_pub.publish(velocity)
        except Exception as err:  # noqa: B902 - a defect costs the message, not the node
            self.errors += 1
            self.get_logger().error(f'{topic}: {type(err).__name__}: {err}',
                                    throttle_duration_sec=10.0)

    def publish_status(self, status, now):
        """Publish ``status`` with the inputs' arrival statuses."""
        self.diagnostics_pub.publish(ad.diagnostic_array(
            self.kit, now, [status] + self.monitor.health(now) + self.jumps.health(), self.NAME))


def seconds(node):
    """Read the node's clock (sim time under ``use_sim_time``) in float seconds.

    ``Clock.now``'s reading without the ``Time`` it wraps it in: the nodes read their clock
    for every input message (the input monitor), and the wrapper was half the cost.
    """
    clock = node.get_clock()
    with clock.handle:
        return clock.handle.get_now().nanoseconds * 1e-9


USAGE = """
usage: {label} [--ros-args [--params-file FILE] [-p NAME:=VALUE] [-r FROM:=TO] ...]

Every parameter with its default, unit, range and meaning: config/nav.yaml in the package's
share folder (`model-aided-nav config` prints it). A key no node has, or a bad value, stops
the node naming it."""


def spin_nodes(build, label, args=None, doc=''):
    """Init, ``build()`` a list of nodes, spin them on one executor until Ctrl-C, tear down.

    ``-h`` / ``--help`` (before ``--ros-args``) prints ``doc`` and the usage. A configuration
    error (a parameter file, a parameter) is reported in one line (``label: …``) and exits
    with status 1. A crash in native code prints the Python stack of every thread to stderr
    (the node's log).
    """
    args = list(sys.argv if args is None else args)
    own = args[:args.index('--ros-args')] if '--ros-args' in args else args
    if '-h' in own or '--help' in own:
        print(doc.strip() + '\n' + USAGE.format(label=label))
        return
    faulthandler.enable()
    try:
        rcl_args, copies = rcl_arguments(args)
    except ConfigError as err:
        print(f'{label}: {err}', file=sys.stderr)
        raise SystemExit(1) from None
    try:
        rclpy.init(args=rcl_args)
    finally:
        for copy in copies:  # rcl has read them
            os.unlink(copy)
    nodes, executor = [], None
    try:
        nodes = build()
        executor = LeanExecutor(nodes, nodes[0].context)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ConfigError, ParameterException) as err:
        print(f'{label}: {err}', file=sys.stderr)
        raise SystemExit(1) from None
    finally:
        if executor is not None:
            executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


def spin(node_class, args=None):
    """Jazzy ``main()`` of one node: ``spin_nodes`` with just it."""
    module = sys.modules[node_class.__module__]
    spin_nodes(lambda: [node_class()], module.__name__.rpartition('.')[2], args, module.__doc__)
