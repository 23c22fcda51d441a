"""LeanExecutor serves what the nodes use: subscriptions, timers, services, QoS events."""

import signal
import subprocess
import sys
import threading
import time

import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from model_aided_nav.nodes.executor import LeanExecutor


def wait(condition, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, 'timed out'
        time.sleep(0.01)


def test_subscriptions_timers_services_and_events(ros_context):
    node = Node('lean', context=ros_context)
    node.declare_parameter('gain', 1.0)
    got, raw, ticks, events = [], [], [], []
    node.create_subscription(String, 'words', lambda m: got.append(m.data), 1000)
    node.create_subscription(String, 'words', raw.append, 1000, raw=True)
    node.create_timer(0.05, lambda: ticks.append(time.monotonic()))
    node.create_subscription(  # a best-effort publisher cannot serve a reliable reader
        String, 'strict', lambda m: None, QoSProfile(depth=10),
        event_callbacks=SubscriptionEventCallbacks(incompatible_qos=events.append))
    lean = LeanExecutor([node], ros_context)
    spinner = threading.Thread(target=lean.spin, daemon=True)
    spinner.start()

    peer = Node('peer', context=ros_context)
    pub = peer.create_publisher(String, 'words', 1000)
    peer.create_publisher(String, 'strict',
                          QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    client = peer.create_client(SetParameters, '/lean/set_parameters')
    other = SingleThreadedExecutor(context=ros_context)
    other.add_node(peer)
    try:
        wait(lambda: pub.get_subscription_count() == 2)
        for k in range(300):
            pub.publish(String(data=str(k)))
        wait(lambda: len(got) == 300 and len(raw) == 300)
        assert got == [str(k) for k in range(300)]  # every message, in order
        assert all(isinstance(r, bytes) for r in raw)
        wait(lambda: len(ticks) >= 5)
        wait(lambda: events)
        assert client.wait_for_service(timeout_sec=10.0)
        future = client.call_async(SetParameters.Request(
            parameters=[Parameter('gain', value=2.5).to_parameter_msg()]))
        other.spin_until_future_complete(future, timeout_sec=10.0)
        assert future.result().results[0].successful
        assert node.get_parameter('gain').value == 2.5
    finally:
        ros_context.try_shutdown()
        spinner.join(5.0)
        assert not spinner.is_alive(), 'spin did not return after the context shut down'
        lean.shutdown()
        other.shutdown()
        peer.destroy_node()
        node.destroy_node()


def test_refuses_what_it_cannot_serve(ros_context):
    node = Node('lean_client', context=ros_context)
    node.create_client(SetParameters, 'somewhere/set_parameters')
    lean = LeanExecutor([node], ros_context)
    with pytest.raises(NotImplementedError, match='clients'):
        lean.spin_once(0)
    lean.shutdown()
    node.destroy_node()


def test_ctrl_c_ends_an_idle_node():
    # No SIGINT guard condition wakes the wait (see the module): the bounded wait must.
    script = ('from rclpy.node import Node\n'
              'from model_aided_nav.nodes.common import spin_nodes\n'
              'spin_nodes(lambda: [Node("idle")], "idle")\n'
              'print("clean", flush=True)\n')
    process = subprocess.Popen([sys.executable, '-c', script], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    try:
        time.sleep(3.0)  # up and waiting
        assert process.poll() is None, process.communicate()[0]
        process.send_signal(signal.SIGINT)
        out = process.communicate(timeout=10.0)[0]
        assert process.returncode == 0 and 'clean' in out, out
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def test_what_it_uses_of_rclpy_internals_is_there(ros_context):
    # rclpy has no public persistent wait set: these are the C extension's names the executor
    # calls. An rclpy that renames one fails here.
    from rclpy.impl.implementation_singleton import rclpy_implementation
    from rclpy.subscription import Subscription

    from model_aided_nav.nodes.executor import _with_info

    for name in ('clear_entities', 'add_subscription', 'add_timer', 'add_guard_condition',
                 'add_service', 'wait', 'get_ready_entities', 'destroy_when_not_in_use'):
        assert hasattr(rclpy_implementation.WaitSet, name), name
    node = Node('pinned', context=ros_context)
    try:
        plain = node.create_subscription(String, 'a', lambda m: None, 10)
        informed = node.create_subscription(String, 'b', lambda m, info: None, 10)
        timer = node.create_timer(1.0, lambda: None)
        service = node.create_service(SetParameters, 'pin', lambda q, r: r)
        assert hasattr(plain.handle, 'take_message') and hasattr(plain.handle, 'pointer')
        assert hasattr(timer.handle, 'is_timer_ready') and hasattr(timer.handle, 'call_timer')
        assert hasattr(service.handle, 'service_take_request')
        # The callback kind is decided as rclpy decides it.
        for sub in (plain, informed):
            assert _with_info(sub.callback) == (
                sub._callback_type is Subscription.CallbackType.WithMessageInfo)
    finally:
        node.destroy_node()
