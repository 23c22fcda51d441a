"""Bags with the faults real sensors produce, derived from the committed ``hugin_3min``.

Shared by the offline robustness test and the node's: each fault sits at its own time, so one
run shows each counted.
"""

import copy
import math
from pathlib import Path

import numpy as np

import msg_adapters as ad
from model_aided_nav.io.bagio import BagReader, BagWriter

FIXTURE = Path(__file__).resolve().parents[1] / 'bags' / 'hugin_3min'
NS = 1_000_000_000


def shifted_stamp(msg, seconds):
    msg = copy.deepcopy(msg)
    ns = ad.stamp_to_ns(msg.header.stamp) + int(seconds * NS)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, NS)
    return msg


def faulty_bag(path):
    """Write the fixture with faults; return what was injected."""
    injected = {'imu_nan': 0, 'imu_duplicate': 0, 'imu_swapped': 0, 'imu_back': 0,
                'imu_wild': 0, 'dvl_huge': 0, 'dvl_spike': 0, 'fix_wild': 0, 'fix_late': 0,
                'depth_nan': 0}
    records = []
    with BagReader(FIXTURE) as bag:
        start = bag.start_ns
        for r in bag.records(list(bag.topics)):
            t = (r.t_recv_ns - start) / NS
            topic, msg, t_recv = r.topic, r.msg, r.t_recv_ns
            if topic == '/imu/data_raw':
                if 40.0 <= t < 40.05:
                    msg = copy.deepcopy(msg)
                    msg.angular_velocity.x = float('nan')
                    injected['imu_nan'] += 1
                elif 45.0 <= t < 45.01:
                    records.append((t_recv, topic, msg))
                    injected['imu_duplicate'] += 1
                elif 50.0 <= t < 50.01:
                    injected['imu_swapped'] += 1
                    held = (t_recv, topic, msg)
                    continue
                elif 60.0 <= t < 70.0:
                    continue  # a 10 s IMU gap
                elif 120.0 <= t < 121.0:
                    msg = shifted_stamp(msg, -30.0)  # the clock jumps back, then recovers
                    injected['imu_back'] += 1
                elif 140.0 <= t < 140.01:
                    msg = shifted_stamp(msg, 3600.0)  # one corrupted stamp, an hour ahead
                    injected['imu_wild'] += 1
            elif topic == '/dvl/twist' and 80.0 <= t < 81.0:
                msg = copy.deepcopy(msg)
                msg.twist.twist.linear.x += 5.0
                injected['dvl_huge'] += 1
            elif topic == '/dvl/twist' and 85.0 <= t < 86.0:
                msg = copy.deepcopy(msg)
                msg.twist.twist.linear.y += 1.0
                injected['dvl_spike'] += 1
            elif topic == '/fix' and 90.0 <= t < 93.0 and not injected['fix_wild']:
                msg = copy.deepcopy(msg)
                msg.latitude += math.degrees(500.0 / 6.37e6)
                injected['fix_wild'] += 1
            elif topic == '/fix' and 100.0 <= t < 103.0 and not injected['fix_late']:
                t_recv += 5 * NS  # arrives 5 s later than it would
                injected['fix_late'] += 1
            elif topic == '/pressure' and 130.0 <= t < 131.0:
                msg = copy.deepcopy(msg)
                msg.fluid_pressure = float('nan')
                injected['depth_nan'] += 1
            records.append((t_recv, topic, msg))
            if topic == '/imu/data_raw' and injected['imu_swapped'] == 1 and 50.01 <= t:
                records.append(held)  # written after its successor: out of order
                injected['imu_swapped'] += 1
    records.sort(key=lambda item: item[0])
    with BagWriter(path, custom_data={'model_aided_nav.datum': '59.4833,10.4667,0.0'}) as out:
        for t_recv, topic, msg in records:
            out.write(topic, t_recv, msg)
    return injected


def rewrite(path, edit, source=FIXTURE):
    """Write ``source`` with ``edit(topic, t, msg)`` applied to each message.

    ``t`` is seconds from the bag start; ``edit`` returns the message to write (a copy if
    changed) or None to drop it.
    """
    with BagReader(source) as bag, BagWriter(path, custom_data=bag.custom_data) as out:
        for r in bag.records(list(bag.topics)):
            msg = edit(r.topic, (r.t_recv_ns - bag.start_ns) / NS, r.msg)
            if msg is not None:
                out.write(r.topic, r.t_recv_ns, msg)
    return path


def split_joint_states(path, source=FIXTURE, lag_s=0.02):
    """Write ``source`` with each JointState split as two drivers on one topic publish it.

    The fins' message first, the propeller's ``lag_s`` later.
    """
    with BagReader(source) as bag, BagWriter(path, custom_data=bag.custom_data) as out:
        for r in bag.records(list(bag.topics)):
            if r.topic != '/actuators/joint_states':
                out.write(r.topic, r.t_recv_ns, r.msg)
                continue
            for names, lag in ((('rudder', 'stern_plane'), 0.0), (('propeller',), lag_s)):
                part = copy.deepcopy(r.msg)
                keep = [i for i, name in enumerate(r.msg.name) if name in names]
                part.name = [r.msg.name[i] for i in keep]
                part.position, part.velocity = (np.asarray(getattr(r.msg, f))[keep]
                                                for f in ('position', 'velocity'))
                if lag:
                    part = shifted_stamp(part, lag)
                out.write(r.topic, r.t_recv_ns + int(lag * NS), part)
    return path


def non_finite_joints(path, every, source=FIXTURE):
    """Write ``source`` with joints' values NaN; return how many messages had one.

    ``every`` maps a joint to n: its value is NaN in the n-th JointState, the 2n-th, ...
    """
    count, k = 0, 0
    with BagReader(source) as bag, BagWriter(path, custom_data=bag.custom_data) as out:
        for r in bag.records(list(bag.topics)):
            msg = r.msg
            if r.topic == '/actuators/joint_states':
                nan = [joint for joint, n in every.items()
                       if k % n == n - 1 and joint in msg.name]
                if nan:
                    msg = copy.deepcopy(msg)
                    for field in ('position', 'velocity'):
                        values = np.array(getattr(msg, field), dtype=float)
                        values[[list(msg.name).index(joint) for joint in nan]] = math.nan
                        setattr(msg, field, values)
                count, k = count + bool(nan), k + 1
            out.write(r.topic, r.t_recv_ns, msg)
    return count
