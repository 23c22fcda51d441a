"""``model-aided-nav simulate SCENARIO --out BAG``: fly a scenario into a rosbag2 bag."""

import time

from model_aided_nav.core.config import ConfigError
from model_aided_nav.sim.scenario import load_scenario
from model_aided_nav.sim.simulate import simulate
from model_aided_nav.tools.errors import ToolError
from model_aided_nav.tools.progress import Progress


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser(
        'simulate', help='fly a scenario into a bag (6-DOF truth, sensors, truth topics)',
        description=__doc__)
    parser.add_argument('scenario', help='a name in config/scenarios (e.g. hugin_dropout) or '
                                         'a scenario YAML file')
    parser.add_argument('--out', required=True, help='bag folder to create (must not exist)')
    parser.add_argument('--seed', type=int, help="random seed (default: the scenario's)")
    parser.add_argument('--duration', type=float, metavar='S',
                        help="seconds to fly (default: the scenario's)")
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    parser.add_argument('--compress', action='store_true', help='zstd chunks (mcap only)')
    parser.set_defaults(func=run)


def run(args):
    """Simulate and report what was written."""
    try:
        scenario = load_scenario(args.scenario, duration_s=args.duration, seed=args.seed)
    except ConfigError as err:
        raise ToolError(str(err)) from None
    progress = Progress(f'simulate {scenario.name}', 1.0)
    start = time.monotonic()
    counts = simulate(scenario, args.out, seed=args.seed, progress=progress.update,
                      storage=args.storage, compress=args.compress)
    progress.close()
    print(f'{args.out}: {scenario.name}, {scenario.duration_s:.0f} s simulated in '
          f'{time.monotonic() - start:.1f} s')
    for topic, count in sorted(counts.items()):
        print(f'  {topic:28} {count:8d}')
    return 0
