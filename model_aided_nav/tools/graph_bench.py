"""What the node graph costs on this machine: the node processes over Fast DDS.

The bag is replayed at ``rate`` into the four processes of the graph (or one ``nav_bringup``):
CPU per process from ``/proc``, resident memory, and IMU-to-``ins/odometry`` latency (both
received by the bench's own subscriber, so the latency is what a consumer on the same machine
sees). surge_estimator_node runs beside the four (its output unused by the default switch)
so that its cost at its real rate is measured too; ``total`` is the four-node graph's.
Nothing here asserts a time: the numbers are reported (``model-aided-nav bench``).
"""

import os
from pathlib import Path
import shutil
import subprocess
import sys
import threading
import time

import numpy as np

from model_aided_nav.io.bagio import BagReader
from model_aided_nav.offline.bench import bag_seconds

GRAPH_NODES = ('fusion_node', 'ins_node', 'aiding_switch_node', 'vehicle_model_node')
EXTRA_NODES = ('surge_estimator_node',)  # measured, not counted in the graph's total
GRAPH_INPUTS = ('imu/data_raw', 'dvl/twist', 'pressure', 'fix', 'compass',
                'actuators/joint_states')


def _executable(name):
    here = Path(sys.executable).parent / name
    if here.exists():
        return str(here)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f'{name}: not next to {sys.executable} and not on PATH')
    return found


def _cpu_seconds(pid):
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _memory_mb(pid):
    values = {}
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        key, _, rest = line.partition(':')
        if key in ('VmRSS', 'VmHWM'):
            values[key] = int(rest.split()[0]) / 1024.0
    return values.get('VmRSS', float('nan')), values.get('VmHWM', float('nan'))


def datum_args(bag, sim_time=True):
    """``--ros-args`` parameters: sim time and the bag's map datum (as ``run`` uses it)."""
    with BagReader(bag) as reader:
        lat, lon, h = (float(v) for v in reader.custom_data['model_aided_nav.datum'].split(','))
    return [*(['-p', 'use_sim_time:=true'] if sim_time else []),
            '-p', f'interfaces.datum_deg_m:=[{lat!r}, {lon!r}, {h!r}]']


def graph(bag, rate=1.0, clock_hz=0.0, bringup=False, report=print):
    """Run the node graph on the bag replayed at ``rate``: CPU, memory, latency.

    ``clock_hz`` 0 is a vehicle's set-up: no ``/clock``, each node on its own clock. Otherwise
    the replay publishes ``/clock`` at that rate and the nodes run on sim time. The graph is
    four processes (and surge_estimator_node, measured beside them), or with ``bringup`` the
    four nodes in one ``nav_bringup`` process.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.serialization import deserialize_message

    import msg_adapters as ad
    from model_aided_nav.io import topics
    from model_aided_nav.nodes.common import input_qos

    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    args = ['--ros-args', *datum_args(bag, sim_time=clock_hz > 0)]  # switch: auto
    counted = ('nav_bringup',) if bringup else GRAPH_NODES
    processes = {name: subprocess.Popen([_executable(name), *args], stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, text=True, env=env)
                 for name in (counted if bringup else (*GRAPH_NODES, *EXTRA_NODES))}
    context = rclpy.Context()
    rclpy.init(context=context)
    received = {'imu/data_raw': [], 'ins/odometry': []}
    node = Node('bench', context=context)
    kit = ad.rclpy_kit()
    types = {'imu/data_raw': topics.INPUTS['imu/data_raw'],
             'ins/odometry': topics.OUTPUTS['ins/odometry']}
    clock = time.perf_counter_ns
    for topic, store in received.items():
        node.create_subscription(kit.cls(types[topic]), topic,
                                 lambda raw, store=store: store.append((clock(), raw)),
                                 input_qos(True, 100000), raw=True)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    player = None
    try:
        deadline = time.monotonic() + 60.0
        while node.count_publishers('ins/odometry') < 1 or node.count_publishers(
                'nav/odometry') < 1:
            if time.monotonic() > deadline:
                raise RuntimeError('the nodes never advertised their outputs')
            time.sleep(0.1)
        player = subprocess.Popen(
            [_executable('model-aided-nav'), 'replay', str(bag), '--rate', str(rate),
             '--clock-hz', str(clock_hz), '--topics', *GRAPH_INPUTS,
             '--wait-for', f'imu/data_raw:{2 if bringup else 3}'],  # ins shares fusion's
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        while not received['imu/data_raw']:
            if player.poll() is not None:
                raise RuntimeError(f'replay ended early:\n{player.stdout.read()}')
            time.sleep(0.01)
        start_wall = time.perf_counter()
        start_cpu = {n: _cpu_seconds(p.pid) for n, p in processes.items()}
        report(f'  replaying {bag_seconds(bag):.0f} s at {rate:g}x into '
               f'{", ".join(processes)}...')
        played = player.communicate(timeout=bag_seconds(bag) / rate * 3 + 120)[0]
        if player.returncode != 0:
            raise RuntimeError(f'replay failed:\n{played}')
        time.sleep(1.0)  # the last messages
        wall = time.perf_counter() - start_wall
        cpu = {n: (_cpu_seconds(p.pid) - start_cpu[n]) / wall * 100.0
               for n, p in processes.items()}
        memory = {n: _memory_mb(p.pid) for n, p in processes.items()}
    finally:
        executor.shutdown()
        spinner.join(5.0)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        for p in processes.values():
            if p.poll() is None:
                p.send_signal(subprocess.signal.SIGINT)
        for p in processes.values():
            try:
                p.wait(10.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if player is not None and player.poll() is None:
            player.kill()
    # A node that does not end cleanly on Ctrl-C (a crash, a hang) is a defect the figures
    # above would hide: say so, with the end of its output.
    exit_codes = {n: p.returncode for n, p in processes.items()}
    for name, code in exit_codes.items():
        if code != 0:
            tail = processes[name].stdout.read()[-1500:]
            report(f'  WARNING: {name} exited {code} on Ctrl-C (SIGKILL after 10 s is -9):\n'
                   f'{tail}')
    imu_cls, odo_cls = kit.cls(types['imu/data_raw']), kit.cls(types['ins/odometry'])
    sent = {ad.stamp_to_ns(deserialize_message(raw, imu_cls).header.stamp): t
            for t, raw in received['imu/data_raw']}
    latency = [t - sent[s] for t, s in (
        (t, ad.stamp_to_ns(deserialize_message(raw, odo_cls).header.stamp))
        for t, raw in received['ins/odometry']) if s in sent]
    lat = np.asarray(latency, dtype=float) * 1e-6
    return {
        'rate': rate, 'clock_hz': clock_hz, 'bag_s': bag_seconds(bag), 'wall_s': wall,
        'bringup': bringup, 'exit_codes': exit_codes,
        'cpu_percent_of_one_core': {**cpu, 'total': sum(cpu[n] for n in counted)},
        'rss_mb': {n: m[0] for n, m in memory.items()},
        'peak_rss_mb': {n: m[1] for n, m in memory.items()},
        'imu_received': len(sent), 'ins_odometry_received': len(received['ins/odometry']),
        'imu_to_ins_odometry_latency_ms': {
            'median': float(np.median(lat)) if lat.size else float('nan'),
            'p99': float(np.percentile(lat, 99)) if lat.size else float('nan'),
            'max': float(lat.max()) if lat.size else float('nan'), 'matched': int(lat.size)},
    }
