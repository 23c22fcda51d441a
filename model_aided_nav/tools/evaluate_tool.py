"""``model-aided-nav evaluate OUT_BAG… [--truth BAG] --json FILE --plots DIR``.

Horizontal error of ``nav/fix`` against ``sim/ground_truth_fix`` (of the same bag or
``--truth``): max, RMS and final over the run and inside each outage window (the run's
``--outage`` options, the scenario's USBL outages, ``--window NAME:T0:T1``), distance
travelled, the share of time inside 1σ and 2σ, and the current estimate against the truth.
Plots in the style of the paper: Fig. 8 (trajectory with the fixes; error with its 1σ
bound), Fig. 7 (current magnitude and direction, 0–360° clockwise from north, eq. 19).
Several bags (more than one, or ``--compare``) share one table and one figure.
"""

import json
from pathlib import Path

import numpy as np

from model_aided_nav.io.bagio import BagError, BagReader
from model_aided_nav.offline import evaluation
from model_aided_nav.tools.errors import ToolError

COLORS = ('tab:red', 'tab:blue', 'tab:green', 'tab:purple', 'tab:orange', 'tab:brown')


def parse_window(text):
    """``NAME:T0:T1`` (s from the bag start) to a tuple."""
    try:
        name, t0, t1 = text.split(':')
        window = (name, float(t0), float(t1))
    except ValueError:
        raise ToolError(f'--window {text!r}: expected NAME:T0:T1') from None
    if not window[2] > window[1]:
        raise ToolError(f'--window {text!r}: T1 must be after T0')
    return window


def label_of(result):
    """Row and legend label of one run: ``--label``, else the bag's name."""
    return result.get('label') or Path(result['bag']).name


def _fmt(value, spec):
    return '—' if value is None else format(value, spec)


def _interval(bounds):
    return f"{'—':>10}" if bounds is None else f'{bounds[0]:4.2f}–{bounds[1]:<5.2f}'


def table(results):
    """Text table: one row per run and window.

    ``consistent``: the 95 % interval of NEES per dof for a consistent filter with the
    run's error correlation there (``Track.nees_spread``).
    """
    lines = [f"{'run':<12} {'window':<14} {'max m':>9} {'RMS m':>9} {'final m':>9} "
             f"{'in 1σ':>6} {'in 2σ':>6} {'NEES/dof':>8} {'consistent':>10} {'dist km':>8}"]
    for r in results:
        rows = [('overall', r['overall'])] + list(r['windows'].items())
        for name, m in rows:
            lines.append(
                f"{label_of(r):<12} {name:<14} {_fmt(m['max_m'], '9.2f')} "
                f"{_fmt(m['rms_m'], '9.2f')} {_fmt(m['final_m'], '9.2f')} "
                f"{_fmt(m['within_1sigma'] and 100 * m['within_1sigma'], '5.0f')}% "
                f"{_fmt(m['within_2sigma'] and 100 * m['within_2sigma'], '5.0f')}% "
                f"{_fmt(m.get('nees_per_dof'), '8.2f')} {_interval(m.get('nees_per_dof_95'))} "
                f"{m['distance_m'] / 1000:8.2f}")
        c = r['current']['rms_error_m_s']
        if c is not None:  # a run that estimated the current, against a truth
            lines.append(f'{label_of(r):<12} current RMS error {100 * c:.2f} cm/s')
    return '\n'.join(lines)


def _fixes(bag_path):
    """Input fixes (lat, lon) of the run's source bag, if it is still there."""
    with BagReader(bag_path) as bag:
        source = evaluation.source_of(bag)
    if source is None or not source.exists():
        return None
    try:
        _, position, _ = evaluation.read_fixes(source, 'fix')
    except (BagError, ValueError, KeyError):
        return None
    return position


def plot(bags, results, truth, out_dir, extra=()):
    """Write fig8_trajectory_error.png and fig7_current.png; return their paths."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from model_aided_nav.core import earth

    out_dir.mkdir(parents=True, exist_ok=True)
    tracks = [evaluation.track(b, truth) for b in bags]
    t0 = tracks[0].t[0]
    fig, (ax_map, ax_err) = plt.subplots(1, 2, figsize=(14, 5.5),
                                         gridspec_kw={'width_ratios': [1, 1.6]})
    ref = tracks[0]
    ax_map.plot(ref.truth_ned[:, 1], ref.truth_ned[:, 0], color='k', lw=1.0, label='truth')
    fixes = _fixes(bags[0])
    for k, (tr, r) in enumerate(zip(tracks, results, strict=True)):
        est = tr.truth_ned + tr.error_ned
        color = COLORS[k % len(COLORS)]
        ax_map.plot(est[:, 1], est[:, 0], color=color, lw=0.8, label=label_of(r))
        minutes = (tr.t - t0) / 60.0
        ax_err.plot(minutes, tr.horizontal, color=color, lw=1.0,
                    label=f"{label_of(r)} (max {r['overall']['max_m']:.1f} m)")
        bound = np.hypot(tr.sigma_ned[:, 0], tr.sigma_ned[:, 1])
        ax_err.fill_between(minutes, 0.0, bound, color=color, alpha=0.12, lw=0)
    if fixes is not None and len(fixes):
        _, truth_fix, _ = evaluation.read_fixes(evaluation.truth_of(bags[0], truth),
                                                'sim/ground_truth_fix')
        datum = earth.Datum(float(truth_fix[0, 0]), float(truth_fix[0, 1]), 0.0)
        f = earth.geodetic_to_ned(fixes[:, 0], fixes[:, 1], fixes[:, 2], datum)
        ax_map.plot(f[:, 1], f[:, 0], '.', color='0.5', ms=2.5, label='position fixes')
    t_end = max(tr.t[-1] for tr in tracks)
    spans = [(n, max(a, t0), min(b, t_end)) for n, (a, b) in
             evaluation.windows(bags[0], extra).items() if a < t_end and b > t0]
    for k, (name, a, b) in enumerate(spans):
        ax_err.axvspan((a - t0) / 60.0, (b - t0) / 60.0, color='0.85', alpha=0.6, zorder=0)
        ax_err.text((a - t0) / 60.0, 0.98 - 0.05 * k, f' {name}', va='top', fontsize=8,
                    color='0.3', transform=ax_err.get_xaxis_transform())
    extent = np.vstack([ref.truth_ned[:, :2]] + [tr.truth_ned[:, :2] + tr.error_ned[:, :2]
                                                  for tr in tracks])
    (n0, e0), (n1, e1) = extent.min(axis=0), extent.max(axis=0)
    margin = 0.05 * max(n1 - n0, e1 - e0, 10.0)
    ax_map.set_xlim(e0 - margin, e1 + margin)
    ax_map.set_ylim(n0 - margin, n1 + margin)
    ax_map.set(xlabel='east (m)', ylabel='north (m)', title='Trajectory')
    ax_map.set_aspect('equal', adjustable='box')
    ax_map.legend(fontsize=8, loc='best')
    ax_err.set(xlabel='time (min)', ylabel='horizontal error (m)',
               title='Horizontal position error (shaded: 1σ bound; grey: outage windows)')
    ax_err.set_yscale('symlog', linthresh=1.0)
    ax_err.grid(True, which='both', alpha=0.3)
    ax_err.legend(fontsize=8, loc='upper right')
    fig.tight_layout()
    paths = [out_dir / 'fig8_trajectory_error.png']
    fig.savefig(paths[0], dpi=120)
    plt.close(fig)

    fig, (ax_mag, ax_dir) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    drawn = False
    for k, (b, r) in enumerate(zip(bags, results, strict=True)):
        current = evaluation.current_errors(b, truth)
        if current is None:
            continue
        t, c, c_true = current
        minutes = (t - t0) / 60.0
        color = COLORS[k % len(COLORS)]
        if not drawn:
            ax_mag.plot(minutes, 100 * np.linalg.norm(c_true[:, :2], axis=1), 'k', lw=1.2,
                        label='truth')
            ax_dir.plot(minutes, evaluation.direction_deg(c_true), 'k.', ms=1.5, label='truth')
            drawn = True
        ax_mag.plot(minutes, 100 * np.linalg.norm(c[:, :2], axis=1), color=color, lw=0.9,
                    label=label_of(r))
        ax_dir.plot(minutes, evaluation.direction_deg(c), '.', color=color, ms=1.5,
                    label=label_of(r))
    ax_mag.set(ylabel='current magnitude (cm/s)', title='Estimated sea current (paper Fig. 7)')
    ax_dir.set(xlabel='time (min)', ylabel='direction (deg, from north, clockwise)',
               ylim=(0, 360), yticks=range(0, 361, 90))
    for ax in (ax_mag, ax_dir):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc='best', markerscale=5)
    fig.tight_layout()
    paths.append(out_dir / 'fig7_current.png')
    fig.savefig(paths[1], dpi=120)
    plt.close(fig)
    return paths


def evaluate(args):
    """Run the sub-command."""
    extra = [parse_window(w) for w in args.window]
    bags = args.bags + args.compare
    if args.label and len(args.label) != len(bags):
        raise ToolError(f'--label: {len(args.label)} given for {len(bags)} bags')
    if args.json and (Path(args.json).is_dir() or not Path(args.json).parent.is_dir()):
        raise ToolError(f'--json {args.json}: expected a file in an existing folder')
    results = []
    for k, bag in enumerate(bags):
        try:
            results.append(evaluation.report(bag, args.truth, extra))
        except (BagError, ValueError) as err:
            raise ToolError(f'{bag}: {err}') from None
        results[-1]['label'] = args.label[k] if args.label else Path(bag).name
    print(table(results))
    if args.json:
        path = Path(args.json)
        tmp = path.with_suffix(path.suffix + '.tmp')
        document = results[0] if len(results) == 1 else {'runs': results}
        tmp.write_text(json.dumps(document, indent=2, allow_nan=False))
        tmp.replace(path)
        print(f'wrote {path}')
    if args.plots:
        for path in plot(bags, results, args.truth, Path(args.plots), extra):
            print(f'wrote {path}')
    return 0


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser('evaluate', help='navigation error of run outputs',
                                   description=__doc__)
    parser.add_argument('bags', nargs='+', metavar='OUT_BAG',
                        help='output bag(s) of run; several share one table and figure')
    parser.add_argument('--compare', nargs='+', default=[], metavar='BAG',
                        help='more output bags for the same table and figure')
    parser.add_argument('--truth', help='bag with sim/ground_truth_fix (default: the input '
                        'bag each run read)')
    parser.add_argument('--label', action='append', default=[], metavar='NAME',
                        help="a run's name in the table and figures, one per bag in order "
                             "(default: the bag's name)")
    parser.add_argument('--json', metavar='FILE', help='write the numbers as JSON')
    parser.add_argument('--plots', metavar='DIR', help='write PNG figures here')
    parser.add_argument('--window', action='append', default=[], metavar='NAME:T0:T1',
                        help='an extra window (s from the bag start); repeatable')
    parser.set_defaults(func=evaluate)
