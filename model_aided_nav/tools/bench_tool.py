"""``model-aided-nav bench [--json FILE] [--quick]``: what the pipeline costs on this machine.

Simulates a deterministic bag (``hugin_dropout``: navigation-grade IMU at 100 Hz, USBL fixes at
1/3 Hz with acoustic latency, DVL at 1 Hz; 1 h, or 30 s with ``--quick``) and reports:

1. the offline pipeline's throughput in each aiding mode (``auto`` and ``both`` fly a DVL
   outage over the middle third), as × real time;
2. where the time of one ``auto`` run goes (timers around the functions doing each part),
   and its bag I/O alone, without the estimation: the ceiling of this I/O stack;
3. the cost of single calls (median and 99th percentile, µs);
4. the node processes over Fast DDS with the bag replayed at 1×: CPU % of one core per
   process and in total, resident memory, IMU-to-``ins/odometry`` latency; as on a vehicle
   (no ``/clock``) in four processes and in one ``nav_bringup``, and in four processes on
   sim time with ``/clock`` at 100 Hz (``--clock-hz``);
5. the machine it ran on.

Times are medians where calls repeat; the pipeline runs ``--repeat`` rounds of the modes. Nothing
else should run meanwhile: the numbers are this machine's, at this moment.
"""

import json
from pathlib import Path
import tempfile

from model_aided_nav.offline import bench
from model_aided_nav.sim.scenario import load_scenario
from model_aided_nav.sim.simulate import simulate
from model_aided_nav.tools import graph_bench
from model_aided_nav.tools.errors import ToolError

SCENARIO = 'hugin_dropout'


def _bag(root, seconds, report):
    path = Path(root) / f'{SCENARIO}_{seconds:.0f}s'
    if not path.exists():
        report(f'simulating {seconds:.0f} s of {SCENARIO} -> {path}')
        simulate(load_scenario(SCENARIO, duration_s=seconds), path)
    return path


def _table(result):
    lines = [f"machine: {result['machine']['cpu']}, {result['machine']['cores']} cores, "
             f"Python {result['machine']['python']}", '']
    t = result['throughput']
    lines.append(f"offline pipeline on {t['bag_s']:.0f} s of bag (100 Hz IMU):")
    for mode in bench.MODES:
        if mode in t:
            lines.append(f"  {mode:<6} {t[mode]['median_wall_s']:8.1f} s  "
                         f"{t[mode]['x_real_time']:7.1f}x real time")
    p = result['profile']
    lines += ['', f"where the time goes ({p['mode']}, {p['wall_s']:.1f} s):"]
    for part, seconds in p['seconds'].items():
        lines.append(f"  {part:<62} {seconds:7.2f} s {100 * seconds / p['wall_s']:5.1f} %")
    lines.append(f"  IMU steps: {p['imu_steps']} forward, {p['imu_steps_repropagated']} "
                 f"re-propagated after late measurements ({p['history_reruns_s']:.1f} s "
                 'inclusive)')
    io = result['io_only']
    lines.append(f"  bag I/O alone, no estimation: read and decode {io['messages_read']} "
                 f"messages {io['read_s']:.1f} s, write {io['messages_written']} "
                 f"{io['write_s']:.1f} s: {io['x_real_time']:.0f}x real time")
    lines += ['', 'per call (µs):           median      p99']
    for name, s in result['per_call'].items():
        if isinstance(s, dict):
            lines.append(f"  {name:<46} {s['median_us']:8.1f} {s['p99_us']:8.1f}")
        else:
            lines.append(f'  {name:<46} {s}')
    for g in result.get('graph', []):
        clock = f"/clock at {g['clock_hz']:g} Hz, sim time" if g['clock_hz'] else \
            'no /clock, as on a vehicle'
        layout = 'one nav_bringup process' if g['bringup'] else 'a process per node'
        lines += ['', f"node graph over DDS, {g['bag_s']:.0f} s replayed at {g['rate']:g}x "
                  f"({layout}, {clock}):"]
        for name, cpu in g['cpu_percent_of_one_core'].items():
            rss = g['rss_mb'].get(name)
            memory = f'  {rss:6.0f} MB resident' if rss is not None else ''
            if name == 'total' and g['bringup']:
                continue
            label = 'total (four nodes)' if name == 'total' else name
            lines.append(f'  {label:<20} {cpu:6.1f} % of one core{memory}')
        lat = g['imu_to_ins_odometry_latency_ms']
        lines.append(f"  IMU -> ins/odometry latency: median {lat['median']:.2f} ms, "
                     f"p99 {lat['p99']:.2f} ms, max {lat['max']:.1f} ms "
                     f"({lat['matched']} of {g['imu_received']} IMU samples)")
    return '\n'.join(lines)


def run_bench(args, report=print):
    """Run every part; return the result dict."""
    if args.repeat < 1:
        raise ToolError(f'--repeat must be at least 1, got {args.repeat}')
    seconds = 30.0 if args.quick else args.duration
    graph_s = 10.0 if args.quick else args.graph_duration
    calls = 300 if args.quick else 5000
    with tempfile.TemporaryDirectory(prefix='bench_') as tmp:
        root = Path(args.work) if args.work else Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        bag = _bag(root, seconds, report)
        result = {'machine': bench.machine(), 'command': 'model-aided-nav bench' + (
            ' --quick' if args.quick else f' --duration {seconds:g}'), 'scenario': SCENARIO}
        report('offline pipeline, per aiding mode:')
        result['throughput'] = bench.throughput(bag, root, repeat=args.repeat, report=report)
        report('profiling one auto run...')
        result['profile'] = bench.profile(bag, root)
        result['io_only'] = bench.io_only(bag, root / 'run_auto')
        report('timing single calls...')
        result['per_call'] = bench.per_call(calls, bag)
        if not args.no_graph:
            report('node graph over DDS...')
            setups = ((0.0, False), (0.0, True), (args.clock_hz, False))
            result['graph'] = [graph_bench.graph(_bag(root, graph_s, report), clock_hz=hz,
                                                 bringup=bringup, report=report)
                               for hz, bringup in setups]
    return result


def bench_command(args):
    """Run the sub-command."""
    result = run_bench(args)
    print()
    print(_table(result))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2, ensure_ascii=False) + '\n')
        print(f'\nwrote {args.json}')
    return 0


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser('bench', help='measure throughput, per-call cost and the '
                                   'node graph on this machine', description=__doc__)
    parser.add_argument('--json', metavar='FILE', help='write every number as JSON')
    parser.add_argument('--quick', action='store_true',
                        help='30-s bag, 10-s graph, fewer calls (a smoke run)')
    parser.add_argument('--duration', type=float, default=3600.0, metavar='S',
                        help='simulated bag for the offline runs (default 3600)')
    parser.add_argument('--graph-duration', type=float, default=120.0, metavar='S',
                        help='bag replayed into the nodes at 1x (default 120)')
    parser.add_argument('--repeat', type=int, default=1, metavar='N',
                        help='runs per aiding mode; the median is reported (default 1)')
    parser.add_argument('--clock-hz', type=float, default=100.0, metavar='HZ',
                        help="the replay's /clock rate for the sim-time graph run "
                        '(default 100)')
    parser.add_argument('--no-graph', action='store_true', help='skip the DDS part')
    parser.add_argument('--work', metavar='DIR',
                        help='keep the bags and runs here (a second bench reuses the bags)')
    parser.set_defaults(func=bench_command)
