"""``model-aided-nav inspect BAG``: check a bag against the topic contract before using it.

Reports, per topic: type, message count, rate, and for stamped contract topics the receive
latency (receive time minus header stamp) and the stamps that repeat or go backwards. A contract
topic of the wrong type is an error (non-zero exit); missing inputs are listed.
"""

import json

import numpy as np

from model_aided_nav import topics as contract
from model_aided_nav.bagio import BagReader
from model_aided_nav.tools.progress import Progress


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser('inspect', help='check a bag against the topic contract',
                                   description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', help='rosbag2 folder, or a .mcap / .db3 file')
    parser.add_argument('--json', metavar='FILE', help='also write the report as JSON')
    parser.set_defaults(func=run)


def _stamp_stats(stamps, recv):
    stamps = np.asarray(stamps, dtype=np.int64)
    recv = np.asarray(recv, dtype=np.int64)
    steps = np.diff(stamps)
    latency = (recv - stamps) * 1e-9
    return {
        'latency_s': {'median': float(np.median(latency)), 'max': float(np.max(latency))},
        'duplicate_stamps': int(np.sum(steps == 0)),
        'backward_stamps': int(np.sum(steps < 0)),
    }


def inspect(path):
    """Return the report of a bag as a dict (see the module docstring)."""
    known = {contract.resolve(name): msgtype for name, msgtype in contract.CONTRACT.items()}
    with BagReader(path) as bag:
        in_contract = {t: known[t] for t in bag.topics if t in known}
        missing = bag.check(contract.INPUTS)
        duration_s = max(bag.end_ns - bag.start_ns, 1) * 1e-9
        stamps = {t: ([], []) for t in in_contract}
        total = sum(bag.topics[t].count for t in in_contract)
        progress = Progress('inspect', total)
        for i, record in enumerate(bag.records(in_contract)):
            if record.t_stamp_ns is not None:
                stamps[record.topic][0].append(record.t_stamp_ns)
                stamps[record.topic][1].append(record.t_recv_ns)
            progress.update(i)
        progress.close()
        report = {'bag': str(path), 'duration_s': duration_s, 'start_ns': bag.start_ns,
                  'missing_inputs': [contract.resolve(m) for m in missing], 'topics': {}}
        for topic, info in sorted(bag.topics.items()):
            entry = {'type': info.msgtype, 'count': info.count,
                     'rate_hz': info.count / duration_s, 'in_contract': topic in known}
            if stamps.get(topic, ([], []))[0]:
                entry.update(_stamp_stats(*stamps[topic]))
            report['topics'][topic] = entry
    return report


def run(args):
    """Print the report; write JSON if asked."""
    report = inspect(args.bag)
    print(f"{report['bag']}: {report['duration_s']:.1f} s")
    print(f"{'topic':32} {'type':44} {'count':>8} {'Hz':>8} {'latency':>9} {'dup':>5} "
          f"{'back':>5}")
    for topic, e in report['topics'].items():
        latency = f"{e['latency_s']['median']:.3f}" if 'latency_s' in e else '-'
        marker = '' if e['in_contract'] else '  (not in contract)'
        print(f"{topic:32} {e['type']:44} {e['count']:8d} {e['rate_hz']:8.2f} {latency:>9} "
              f"{e.get('duplicate_stamps', '-'):>5} {e.get('backward_stamps', '-'):>5}{marker}")
    if report['missing_inputs']:
        print('missing inputs: ' + ', '.join(report['missing_inputs']))
    if args.json:
        with open(args.json, 'w') as stream:
            json.dump(report, stream, indent=2)
    return 0
