"""Run node executables on a replayed bag and record what they publish (for the ROS tests)."""

from contextlib import contextmanager
import math
import subprocess
import threading
import time

import numpy as np
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import deserialize_message

import msg_adapters as ad
from model_aided_nav.io import topics
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.nodes.common import input_qos


def statuses(msg):
    """{status name: {key: value}} of a DiagnosticArray."""
    return {s.name: {kv.key: kv.value for kv in s.values} for s in msg.status}


def odometry_positions(messages):
    """{stamp ns: ENU map position} of Odometry messages."""
    return {ad.stamp_to_ns(m.header.stamp): (m.pose.pose.position.x, m.pose.pose.position.y,
                                             m.pose.pose.position.z) for m in messages}


def offline_outputs(bag_path):
    """nav/odometry positions and horizontal 1σ, and diagnostics, by stamp of an output bag."""
    with BagReader(bag_path) as bag:
        odometry = [r.msg for r in bag.records(['nav/odometry'])]
        return {'nav': odometry_positions(odometry),
                'sigma': {ad.stamp_to_ns(m.header.stamp): math.sqrt(
                    m.pose.covariance[0] + m.pose.covariance[7]) for m in odometry},
                'diagnostics': {r.t_stamp_ns: statuses(r.msg)
                                for r in bag.records(['diagnostics'])}}


def off_by(nav, offline):
    """``(stamps, distances)``: the outputs in both, and how far apart (m)."""
    common = sorted(set(nav) & set(offline['nav']))
    return common, np.array([np.linalg.norm(np.subtract(nav[t], offline['nav'][t]))
                             for t in common])


def behind(common, errors, offline, bound_m=0.5, catch_up_s=0.5):
    """Say which outputs are further than ``bound_m`` from offline without being just late.

    Over DDS a measurement, or the switch's decision to use one, can reach fusion_node after
    an output it came before offline; that output then lacks the measurement's correction,
    which the next one holds. In the filter's first seconds one correction moves the state by
    metres (the first DVL velocity the switch accepts: 1.47 m on ``hugin_3min``). Such an
    output counts as late, not wrong, if it is off by less than the offline horizontal 1σ
    there and an output at most ``catch_up_s`` later is back within ``bound_m``.

    Returns ``(wrong, late)``: what is wrong ('' if nothing), a line on the late outputs.
    """
    t = np.array(common) * 1e-9
    back = np.flatnonzero(errors < bound_m)
    wrong, late = [], []
    for i in np.flatnonzero(errors >= bound_m):
        j = np.searchsorted(back, i)
        sigma = offline['sigma'][common[i]]
        where = (f'{errors[i]:.3f} m at {t[i] - t[0]:.1f} s after the first output, where '
                 f'the offline horizontal 1σ is {sigma:.2f} m')
        if j < len(back) and t[back[j]] - t[i] <= catch_up_s and errors[i] < sigma:
            late.append(where)
        else:
            wrong.append(where)
    if wrong:
        wrong = (f'{len(wrong)} outputs off by {bound_m} m or more and not back within it '
                 f'{catch_up_s} s later; the first: ' + '; '.join(wrong[:3]))
    return wrong or '', f'{len(late)} late: ' + '; '.join(late) if late else 'none late'


@contextmanager
def spinning(context, *nodes):
    """Spin ``nodes`` on an executor thread for the ``with`` block; destroy them after."""
    executor = SingleThreadedExecutor(context=context)
    for node in nodes:
        executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield
    finally:
        executor.shutdown()
        thread.join(5.0)
        for node in nodes:
            node.destroy_node()


class Recorder(Node):
    """Keeps every message of the given output topics, serialized (cheap in the callback)."""

    def __init__(self, context, names):
        super().__init__('recorder', context=context)
        self.raw = {t: [] for t in names}
        self.marks = []  # {topic: count} at the end of each replay (``replay_through``)
        self.kit = ad.rclpy_kit()
        for topic, store in self.raw.items():
            self.create_subscription(self.kit.cls(topics.OUTPUTS[topic]), topic, store.append,
                                     input_qos(True, 100000), raw=True)

    def messages(self, topic, replay=None):
        """Return the messages received on ``topic`` (during one replay: 0, 1, …), deserialized."""
        cls = self.kit.cls(topics.OUTPUTS[topic])
        raw = self.raw[topic]
        if replay is not None:
            raw = raw[self.marks[replay - 1][topic] if replay else 0:self.marks[replay][topic]]
        return [deserialize_message(m, cls) for m in raw]

    def messages_at(self, topic, index):
        """Return one received message of ``topic``, deserialized."""
        return deserialize_message(self.raw[topic][index], self.kit.cls(topics.OUTPUTS[topic]))

    def settle(self, quiet_s=1.5, timeout_s=60.0, done=None, periodic=()):
        """Wait until the nodes have worked off their queues: no output for ``quiet_s``.

        Topics in ``periodic`` do not count (diagnostics on the wall clock never stop).

        With ``done`` (a predicate on the recorder), first wait until it holds: a loaded
        process can pause for longer than ``quiet_s`` with work still queued.
        """
        deadline = time.monotonic() + timeout_s
        while done is not None and not done(self):
            if time.monotonic() > deadline:
                raise AssertionError('the nodes never finished the bag')
            time.sleep(0.2)
        last = None
        while time.monotonic() < deadline:
            now = sum(len(m) for t, m in self.raw.items() if t not in periodic)
            if now == last:
                return
            last = now
            time.sleep(quiet_s)
        raise AssertionError('the nodes never went quiet')


def stop(process, timeout=10.0):
    """SIGINT a node process; return (exit code, its output)."""
    process.send_signal(subprocess.signal.SIGINT)
    out, _ = process.communicate(timeout=timeout)
    return process.returncode, out


# Every queue of the graph holds a whole committed bag: on a loaded machine (CI) a node may
# fall behind the replay and catch up afterwards, but it must not lose a message. Whether it
# keeps up at 1x is the bench's business, not the tests'.
QUEUE = 50000


def last_stamp(topic, stamp_ns):
    """Return a ``settle`` predicate: ``topic`` has a message stamped at/after ``stamp_ns``.

    The latest message counts only if it came in the replay under way (``Recorder.marks``).
    """
    def done(recorder):
        if len(recorder.raw[topic]) <= (recorder.marks[-1][topic] if recorder.marks else 0):
            return False
        return ad.stamp_to_ns(recorder.messages_at(topic, -1).header.stamp) >= stamp_ns
    return done


def replay_through(context, launch, nodes, bag_path, inputs, wait_for, outputs, rate,
                   done=None, times=1, replay_args=(), periodic=()):
    """Start ``nodes`` ({name: ros args}), replay ``inputs`` of the bag, record ``outputs``.

    ``done``: see ``Recorder.settle``. The bag is replayed ``times`` times into the same
    nodes, each replay once the nodes have settled from the one before. ``replay_args`` go
    to ``replay`` (``--clock-hz 0``: no ``/clock``); ``periodic``: see ``Recorder.settle``.

    Returns the recorder, the replay's printed counts and {node: (exit code, output)}.
    """
    deep = ['-p', f'ros.input_depth:={QUEUE}']
    processes = {name: launch(name, '--ros-args', *deep, *args) for name, args in nodes.items()}
    recorder = Recorder(context, outputs)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        deadline = time.monotonic() + 30.0
        while any(recorder.count_publishers(t) < 1 for t in outputs):
            assert time.monotonic() < deadline, 'the nodes never advertised their outputs'
            time.sleep(0.05)
        for _ in range(times):
            player = launch('model-aided-nav', 'replay', str(bag_path), '--rate', str(rate),
                            '--depth', str(QUEUE), '--topics', *inputs, '--wait-for', *wait_for,
                            *replay_args)
            played = player.communicate(timeout=900)[0]
            assert player.returncode == 0, played
            recorder.settle(timeout_s=600.0, done=done, periodic=periodic)
            recorder.marks.append({t: len(m) for t, m in recorder.raw.items()})
        codes = {name: stop(p) for name, p in processes.items()}
    finally:
        executor.shutdown()
        thread.join(5.0)
        recorder.destroy_node()
    for name, (code, output) in codes.items():
        assert code == 0, f'{name} exited {code}:\n{output[-2000:]}'
    return recorder, played, codes
