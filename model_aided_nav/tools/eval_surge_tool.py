"""``model-aided-nav eval-surge BAG… --model MODEL.npz [--model …] --json FILE``.

The DL paper's Tables 2-3 on held-out bags: surge MAE and MAPE of the propeller model, the
kinetic model and each network against the reference surge, per bag and over all of them, and
a figure per bag like its Fig. 12 (predicted vs reference surge per estimator). numpy only.
"""

import json
from pathlib import Path

import numpy as np

from model_aided_nav.core.config import ConfigError
from model_aided_nav.core.surge_net import SurgeNet, SurgeNetError
from model_aided_nav.core.vehicle import load_vehicle
from model_aided_nav.io.resources import find
from model_aided_nav.io.settings import load_nav_config
from model_aided_nav.offline import surge_eval
from model_aided_nav.offline.surge_data import SurgeDataError
from model_aided_nav.offline.trials import REFERENCES
from model_aided_nav.tools.errors import ToolError


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser(
        'eval-surge', help='score surge networks, the propeller and the kinetic model on bags',
        description=__doc__)
    parser.add_argument('bags', nargs='+', metavar='BAG', help='held-out bags')
    parser.add_argument('--model', action='append', required=True, metavar='MODEL',
                        help='network file (or a name in models/); repeat for several')
    parser.add_argument('--vehicle', default='remus100',
                        help='vehicle file: joints, the propeller model k_p, the kinetic model')
    parser.add_argument('--reference', default='auto', choices=REFERENCES)
    parser.add_argument('--config', action='append', metavar='YAML',
                        help='navigation YAML for a DVL-aided reference run; '
                        'repeat to overlay files in order')
    parser.add_argument('--json', help='write the scores as JSON')
    parser.add_argument('--plots', help='folder for the Fig. 12-style figures')
    parser.add_argument('--dead-reckon', metavar='T0:T1',
                        help='also dead-reckon each estimator (eq. 5) over T0..T1 s from the '
                        'bag start against the simulator truth')
    parser.set_defaults(func=run)


def run(args):
    """Score, print the table, write JSON and figures."""
    try:
        vehicle = load_vehicle(find('config/vehicles', args.vehicle))
        config = load_nav_config(args.config) if args.config else None
        nets = {}
        for name in args.model:
            path = find('models', name, suffix='.npz')
            net = SurgeNet.load(path)
            stem = Path(path).stem
            label = net.arch if stem == net.arch else f'{net.arch} ({stem})'
            while label in nets:  # the same file name twice
                label += "'"
            nets[label] = net
    except (ConfigError, SurgeNetError, ValueError) as err:
        raise ToolError(str(err)) from None
    window = None
    if args.dead_reckon:
        try:
            window = tuple(float(x) for x in args.dead_reckon.split(':'))
        except ValueError:
            window = ()
        if len(window) != 2 or not window[1] > window[0]:
            raise ToolError(f'--dead-reckon {args.dead_reckon!r}: expected T0:T1 with T1 > T0')
    results = []
    for bag in args.bags:
        try:
            results.append(surge_eval.evaluate_bag(bag, vehicle, nets, args.reference, config,
                                                   dead_reckon=window))
        except (SurgeDataError, SurgeNetError, ValueError) as err:
            raise ToolError(str(err)) from None
    print(table(results))
    for r in results:
        for name, d in r.get('dead_reckoning', {}).items():
            print(f'{Path(r["bag"]).name}: dead reckoning (eq. 5) with {name} surge over '
                  f'{d["window_s"][0]:.0f}-{d["window_s"][1]:.0f} s: max {d["max_m"]:.1f} m, '
                  f'final {d["final_m"]:.1f} m')
    if args.json:
        with open(args.json, 'w') as stream:
            json.dump({'vehicle': str(args.vehicle), 'models': args.model,
                       'bags': [{k: r[k] for k in ('bag', 'reference_kind', 'estimators',
                                                   'dead_reckoning') if k in r}
                                for r in results],
                       'all': pooled(results)}, stream, indent=2)
    if args.plots:
        for path in plot(results, Path(args.plots)):
            print(f'wrote {path}')
    return 0


def pooled(results):
    """Scores over every bag's samples together."""
    names = results[0]['estimators']
    return {name: surge_eval.scores(
        np.concatenate([r['predicted'][name] for r in results]),
        np.concatenate([r['reference'] for r in results])) for name in names}


def table(results):
    """Text table: one row per estimator, MAE (m/s) and MAPE (%) per bag, ratio to the PM."""
    names = list(results[0]['estimators'])
    columns = [(Path(r['bag']).name, r['estimators']) for r in results]
    if len(results) > 1:
        columns.append(('all bags', pooled(results)))
    head = f'{"estimator":28}' + ''.join(f' | {c[:26]:>26}' for c, _ in columns)
    lines = [head, f'{"":28}' + ' | MAE m/s  MAPE %  ×PM    ' * len(columns),
             '-' * len(head)]
    for name in names:
        cells = []
        for _, scores in columns:
            s = scores[name]
            pm = scores.get('propeller model')
            ratio = f'{s["mae_m_s"] / pm["mae_m_s"]:5.2f}' if pm else '    –'
            cells.append(f' | {s["mae_m_s"]:7.4f}  {s["mape_pct"]:6.2f}  {ratio}   ')
        lines.append(f'{name:28}' + ''.join(cells))
    counts = ', '.join(str(r['estimators'][names[0]]['samples']) for r in results)
    lines.append(f'samples: {counts} (grid times where every estimator has an output)')
    return '\n'.join(lines)


def plot(results, out_dir):
    """One figure per bag: predicted vs reference surge, a panel per estimator (Fig. 12)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for r in results:
        names = list(r['predicted'])
        fig, axes = plt.subplots(len(names), 1, figsize=(11, 2.1 * len(names) + 0.6),
                                 sharex=True, squeeze=False)
        minutes = r['t'] / 60.0
        for ax, name in zip(axes[:, 0], names, strict=True):
            s = r['estimators'][name]
            ax.plot(minutes, r['reference'], color='k', lw=1.0, label='reference')
            ax.plot(minutes, r['predicted'][name], color='tab:red', lw=0.8, label=name)
            ax.set_ylabel('surge (m/s)')
            ax.set_title(f'{name}: MAE {s["mae_m_s"]:.4f} m/s, MAPE {s["mape_pct"]:.2f} %',
                         fontsize=9)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8, loc='lower right')
        axes[-1, 0].set_xlabel('time (min)')
        fig.suptitle(f'{Path(r["bag"]).name}: water-relative surge ({r["reference_kind"]})',
                     fontsize=10)
        fig.tight_layout()
        path = out_dir / f'surge_{Path(r["bag"]).name}.png'
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
