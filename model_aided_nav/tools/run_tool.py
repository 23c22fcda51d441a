"""``model-aided-nav run BAG --out OUT_BAG``: the offline pipeline (no DDS), deterministic."""

from model_aided_nav.core.config import ConfigError
from model_aided_nav.core.switch import MODES
from model_aided_nav.io.settings import given_keys, load_nav_config
from model_aided_nav.offline.pipeline import Outage, run_offline
from model_aided_nav.tools.errors import ToolError
from model_aided_nav.tools.progress import Progress


LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}
EVENTS_SHOWN = 20


def parse_init_error(text):
    """``vel=0.1,att_deg=2.5,ba_mg=15,bg_deg_h=15`` to a dict of floats."""
    out = {}
    for item in text.split(','):
        key, _, value = item.partition('=')
        if key not in ('vel', 'att_deg', 'ba_mg', 'bg_deg_h') or not value:
            raise ToolError(f'--init-error {text!r}: items are vel=, att_deg=, ba_mg=, bg_deg_h=')
        out[key] = float(value)
    return out


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser('run', help='run the navigation filter on a bag',
                                   description=__doc__)
    parser.add_argument('bag', help='input bag (rosbag2 folder, .mcap or .db3)')
    parser.add_argument('--out', required=True, help='output bag folder (must not exist)')
    parser.add_argument('--config', action='append', metavar='YAML',
                        help='navigation YAML (default: built-in defaults); '
                        'repeat to overlay files in order')
    parser.add_argument('--aiding', default='dvl', choices=MODES,
                        help='velocity aiding: dvl (traditional aided INS), model (the vehicle '
                        'model of interfaces.vehicle), auto (DVL while it is valid, else the '
                        'model), both (DVL and model together), dl (the surge network of '
                        'surge_estimator.model), none; switch.model_source picks the model of '
                        'auto and both')
    parser.add_argument('--outage', action='append', default=[], metavar='SENSOR:T0:T1',
                        help='drop a sensor in a window (s from the bag start); repeatable')
    parser.add_argument('--init-from-truth', action='store_true',
                        help='seed the initial state from the simulator truth (evaluation only)')
    parser.add_argument('--init-error', metavar='vel=..,att_deg=..,ba_mg=..,bg_deg_h=..',
                        help='with --init-from-truth: draw the initial error from these 1σ')
    parser.add_argument('--seed', type=int, default=0, help='for --init-error draws')
    parser.add_argument('--ignore-tf-static', action='store_true',
                        help="keep the configured mountings where --config gives none (by "
                             "default those come from the bag's /tf_static)")
    parser.set_defaults(func=run)


def run(args):
    """Run and summarize."""
    try:
        config = load_nav_config(args.config)
        given = None if args.ignore_tf_static else given_keys(args.config)
        outages = [Outage.parse(text) for text in args.outage]
    except (ConfigError, ValueError) as err:
        raise ToolError(str(err)) from None
    if args.init_error and not args.init_from_truth:
        raise ToolError('--init-error needs --init-from-truth')
    init_error = parse_init_error(args.init_error) if args.init_error else None
    progress = Progress('run', 1.0)
    try:
        summary = run_offline(args.bag, args.out, config, aiding=args.aiding, outages=outages,
                              init_from_truth=args.init_from_truth, init_error=init_error,
                              seed=args.seed, progress=progress.update, given=given)
    except ValueError as err:
        raise ToolError(str(err)) from None
    finally:
        progress.close()
    seeded = ' (initial state seeded from truth)' if summary['seeded_from_truth'] else ''
    print(f'{args.out}: aiding {args.aiding}{seeded}')
    if summary['mountings_from_tf']:
        print('  mountings from /tf_static: ' + ', '.join(
            f'{sensor} ({frame})' for sensor, frame in summary['mountings_from_tf'].items()))
    for sensor, s in summary['stats'].items():
        print(f"  {sensor:8} received {s['received']:7d} applied {s['applied']:7d} "
              f"invalid {s['rejected_invalid']:5d} gated {s['rejected_gate']:5d} "
              f"stale {s['rejected_stale']:5d} ahead {s['rejected_ahead']:5d}")
    surge = summary['surge_estimator']
    if surge:
        print(f"  surge network {surge['model']}: {surge['published']} outputs, "
              f"{surge['rows.invalid_rows']} grid rows not formed, "
              f"{surge['rows.out_of_range']} outside the training range")
    if summary['missing_inputs']:
        print('  missing inputs: ' + ', '.join(summary['missing_inputs']))
    events = summary['events']
    for e in events[:EVENTS_SHOWN]:
        print(f"  at {e['t_s']:7.1f} s {LEVELS[e['level']]:5} {e['sensor']}: {e['message']}")
    if len(events) > EVENTS_SHOWN:
        print(f'  ... {len(events) - EVENTS_SHOWN} more re-initializations (diagnostics)')
    for status in summary['health']:
        print(f"warning: at the end {status['name']} was {LEVELS[status['level']]}: "
              f"{status['message']}")
    return 0
