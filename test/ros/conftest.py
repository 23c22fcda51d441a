"""ROS tests: real nodes over Fast DDS, isolated from any other graph on the machine.

Every participant of this pytest (its own nodes and the node processes it starts) uses a
domain of its own and localhost-only discovery, set before rclpy starts: derived from the
process id, and under pytest-xdist offset by the worker's number, so that the workers'
replays run side by side without mixing.
"""

import os
import subprocess
import sys
import time

import pytest

WORKER = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:])
DOMAIN = str(1 + (os.getpid() % 20) * 5 + WORKER % 5)  # 1-100
os.environ['ROS_DOMAIN_ID'] = DOMAIN
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')


@pytest.fixture
def ros_context():
    """Give the test an rclpy ``Context`` of its own, shut down after the test."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


@pytest.fixture
def launch():
    """Start the package's executables (``launch('fusion_node', '--ros-args', ...)``).

    Each is stopped with SIGINT at the end of the test, if it still runs.
    """
    processes = []

    def start(executable, *args):
        path = os.path.join(os.path.dirname(sys.executable), executable)
        process = subprocess.Popen([path, *args], stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True)
        processes.append(process)
        return process
    try:
        yield start
    finally:
        for process in processes:
            if process.poll() is None:
                process.send_signal(subprocess.signal.SIGINT)
        deadline = time.monotonic() + 10.0
        for process in processes:
            try:
                process.wait(max(deadline - time.monotonic(), 0.1))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()

