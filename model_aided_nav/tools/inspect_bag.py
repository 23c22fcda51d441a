"""``model-aided-nav inspect BAG``: check a bag against the topic contract before using it.

Reports, per topic: type, message count, rate by its stamps, the longest stamp gap, messages
with a non-finite value (NaN, inf: a DVL's "no bottom lock" is one), stamps that repeat or go
backwards, the receive latency (receive time minus stamp), the covariance convention its
messages use (given, -1 "not provided", zeros "unknown"; per field in the JSON) and the
frame_ids (a frame_id that changes is flagged). NaN in a JointState is a joint value not
reported, not counted.

It is a check: the exit status is 1, with the problems listed, when a required input is
missing (``imu/data_raw``, and each ``--require``), when an input's stamps go backwards, when
the IMU has a gap longer than ``fusion.imu.gap_s`` (``--config``; 0.5 s by default) or a
non-finite sample, or beyond a ``--max-gap`` / ``--max-nan`` given for a topic. A contract
topic of the wrong type is an error too.
"""

import json
import math
from operator import attrgetter

import numpy as np

from model_aided_nav.core.config import ConfigError
from model_aided_nav.io import topics as contract
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.io.settings import load_nav_config
from model_aided_nav.tools.errors import ToolError
from model_aided_nav.tools.progress import Progress

IMU = '/imu/data_raw'
HEADER = ('header',)
NAN_MEANS_UNSET = {'sensor_msgs/msg/JointState'}  # NaN: a joint value not reported


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser('inspect', help='check a bag against the topic contract',
                                   description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', help='rosbag2 folder, or a .mcap / .db3 file')
    parser.add_argument('--json', metavar='FILE', help='also write the report as JSON')
    parser.add_argument('--config', action='append', metavar='YAML',
                        help="navigation YAML: the IMU's gap limit (fusion.imu.gap_s)")
    parser.add_argument('--require', action='append', default=[], metavar='TOPIC',
                        help='an input that must be in the bag (besides imu/data_raw)')
    parser.add_argument('--max-gap', action='append', default=[], metavar='TOPIC:S',
                        help='longest stamp gap allowed on a topic, s')
    parser.add_argument('--max-nan', action='append', default=[], metavar='TOPIC:N',
                        help='most messages with a non-finite value allowed on a topic')
    parser.set_defaults(func=run)


def _limits(items, option, kind):
    out = {}
    for item in items:
        topic, _, value = item.rpartition(':')
        try:
            number = kind(value)
        except ValueError:
            number = None
        if not topic or number is None or number < 0:
            raise ToolError(f'{option} {item!r}: expected TOPIC:{"S" if kind is float else "N"}')
        out[contract.resolve(topic)] = number
    return out


def _fields(msg):
    """Return the dotted paths of a message's numbers and of its covariances, apart.

    Numbers: float and numeric-array fields outside the header and the covariances. A message
    type's fields are the same in every message, so a topic walks them once.
    """
    numbers, covariances, stack = [], [], [('', msg)]
    while stack:
        prefix, value = stack.pop()
        for name in value.__dataclass_fields__:
            field = getattr(value, name)
            if name in HEADER:
                continue
            if 'covariance' in name:
                if isinstance(field, np.ndarray):
                    covariances.append(prefix + name)
            elif isinstance(field, (float, np.ndarray)):
                numbers.append(prefix + name)
            elif hasattr(field, '__dataclass_fields__'):
                stack.append((f'{prefix}{name}.', field))
    return numbers, covariances


def _finite(value):
    if isinstance(value, float):
        return math.isfinite(value)
    return value.dtype.kind != 'f' or bool(np.isfinite(value).all())


def _covariance_kind(field):
    """'given', '-1' (not provided) or 'zeros' (unknown) of a covariance field; None if empty."""
    if not field.size:
        return None
    return '-1' if field.flat[0] == -1.0 else 'zeros' if not np.any(field) else 'given'


class _Topic:
    """What ``inspect`` gathers of one topic, message by message."""

    def __init__(self, msgtype):
        self.stamps, self.recv, self.non_finite = [], [], 0
        self.covariances, self.frames = {}, {}  # {field: {kind: count}}, {frame_id: count}
        self.nan_counts = msgtype not in NAN_MEANS_UNSET
        self._paths = None  # (number paths, covariance paths), from the first message

    def add(self, record):
        msg = record.msg
        if record.t_stamp_ns is not None:
            self.stamps.append(record.t_stamp_ns)
            self.recv.append(record.t_recv_ns)
        frame = getattr(getattr(msg, 'header', None), 'frame_id', None)
        if frame is not None:
            self.frames[frame] = self.frames.get(frame, 0) + 1
        if self._paths is None:
            self._paths = _fields(msg)
        numbers, covariances = self._paths
        for name in covariances:
            kind = _covariance_kind(attrgetter(name)(msg))
            if kind is not None:
                kinds = self.covariances.setdefault(name, {})
                kinds[kind] = kinds.get(kind, 0) + 1
        if self.nan_counts and numbers:
            values = attrgetter(*numbers)(msg)
            values = values if len(numbers) > 1 else (values,)
            self.non_finite += not all(_finite(v) for v in values)

    def report(self):
        out = {'non_finite': self.non_finite if self.nan_counts else None,
               'frame_ids': self.frames, 'covariance': self.covariances}
        if self.stamps:
            stamps = np.asarray(self.stamps, dtype=np.int64)
            steps = np.diff(stamps) * 1e-9
            forward = steps[steps > 0]
            latency = (np.asarray(self.recv, dtype=np.int64) - stamps) * 1e-9
            out.update({
                'stamp_rate_hz': 1.0 / float(np.median(forward)) if len(forward) else None,
                'max_gap_s': float(steps.max()) if len(steps) else 0.0,
                'latency_s': {'median': float(np.median(latency)),
                              'max': float(np.max(latency))},
                'duplicate_stamps': int(np.sum(steps == 0)),
                'backward_stamps': int(np.sum(steps < 0))})
        return out


def inspect(path, required=(), max_gap=None, max_nan=None):
    """Return the report of a bag as a dict, with its ``problems`` (see the module docstring).

    ``max_gap`` / ``max_nan``: {topic: limit}; the IMU's defaults are 0.5 s and 0.
    """
    max_gap = {IMU: 0.5, **(max_gap or {})}
    max_nan = {IMU: 0, **(max_nan or {})}
    known = {contract.resolve(name): msgtype for name, msgtype in contract.CONTRACT.items()}
    inputs = {contract.resolve(name) for name in contract.INPUTS}
    with BagReader(path) as bag:
        in_contract = {t: known[t] for t in bag.topics if t in known}
        missing = [contract.resolve(m) for m in bag.check(contract.INPUTS)]
        duration_s = max(bag.end_ns - bag.start_ns, 1) * 1e-9
        gathered = {t: _Topic(bag.topics[t].msgtype) for t in in_contract}
        total = sum(bag.topics[t].count for t in in_contract)
        progress = Progress('inspect', total)
        for i, record in enumerate(bag.records(in_contract)):
            gathered[record.topic].add(record)
            progress.update(i)
        progress.close()
        report = {'bag': str(path), 'duration_s': duration_s, 'start_ns': bag.start_ns,
                  'missing_inputs': missing, 'topics': {}, 'problems': []}
        for topic, info in sorted(bag.topics.items()):
            entry = {'type': info.msgtype, 'count': info.count,
                     'rate_hz': info.count / duration_s, 'in_contract': topic in known}
            if topic in gathered:
                entry.update(gathered[topic].report())
            report['topics'][topic] = entry
    problems = report['problems']
    for topic in [IMU, *(contract.resolve(r) for r in required)]:
        if topic not in report['topics']:
            problems.append(f'{topic}: required, not in the bag')
    for topic, e in report['topics'].items():
        if e.get('backward_stamps') and topic in inputs:
            problems.append(f'{topic}: {e["backward_stamps"]} stamps go backwards')
        if topic in max_gap and e.get('max_gap_s', 0.0) > max_gap[topic]:
            problems.append(f'{topic}: a {e["max_gap_s"]:.3g}-s gap in its stamps (limit '
                            f'{max_gap[topic]:g} s)')
        if topic in max_nan and (e.get('non_finite') or 0) > max_nan[topic]:
            problems.append(f'{topic}: {e["non_finite"]} messages with a non-finite value '
                            f'(limit {max_nan[topic]})')
    return report


def _frames(frames):
    names = sorted(frames, key=frames.get, reverse=True)
    if not names:
        return '-'
    first = names[0] or "''"
    return first + (f' (+{len(names) - 1} more: it changes)' if len(names) > 1 else '')


def _covariance(fields):
    return '/'.join(sorted({k for kinds in fields.values() for k in kinds})) or '-'


def _or_dash(value):
    return '-' if value is None else value


def run(args):
    """Print the report; write JSON if asked; exit 1 with the problems if there are any."""
    try:
        gap_s = load_nav_config(args.config).fusion.imu.gap_s if args.config else 0.5
    except ConfigError as err:
        raise ToolError(str(err)) from None
    report = inspect(args.bag, args.require,
                     {IMU: gap_s, **_limits(args.max_gap, '--max-gap', float)},
                     _limits(args.max_nan, '--max-nan', int))
    print(f"{report['bag']}: {report['duration_s']:.1f} s")
    print(f"{'topic':28} {'type':42} {'count':>7} {'Hz':>7} {'max gap':>8} {'NaN':>5} "
          f"{'dup':>4} {'back':>4} {'latency':>8}  {'covariance':14} frame_id")
    for topic, e in report['topics'].items():
        latency = f"{e['latency_s']['median']:.3f}" if 'latency_s' in e else '-'
        rate = e.get('stamp_rate_hz') or e['rate_hz']
        gap = f"{e['max_gap_s']:.3g}" if 'max_gap_s' in e else '-'
        marker = '' if e['in_contract'] else '  (not in contract)'
        print(f"{topic:28} {e['type']:42} {e['count']:7d} {rate:7.2f} {gap:>8} "
              f"{_or_dash(e.get('non_finite')):>5} {_or_dash(e.get('duplicate_stamps')):>4} "
              f"{_or_dash(e.get('backward_stamps')):>4} {latency:>8}  "
              f"{_covariance(e.get('covariance', {})):14} {_frames(e.get('frame_ids', {}))}"
              f"{marker}")
    if report['missing_inputs']:
        print('missing inputs: ' + ', '.join(report['missing_inputs']))
    if args.json:
        with open(args.json, 'w') as stream:
            json.dump(report, stream, indent=2)
    if report['problems']:
        print('problems:\n' + '\n'.join(f'  {p}' for p in report['problems']))
        raise ToolError(f'{args.bag}: {len(report["problems"])} problem'
                        f'{"s" if len(report["problems"]) > 1 else ""} (listed above)')
    return 0
