"""``model-aided-nav identify BAG… --out VEHICLE.yaml``: fit the vehicle model to trial bags."""

import json

from model_aided_nav.core.config import ConfigError
from model_aided_nav.core.identification import IdentificationError
from model_aided_nav.core.vehicle import load_vehicle
from model_aided_nav.io.resources import find
from model_aided_nav.io.settings import load_nav_config
from model_aided_nav.offline.identify import HOLD_OUT, KINDS, identify_bags, write_vehicle
from model_aided_nav.offline.trials import REFERENCES
from model_aided_nav.tools.errors import ToolError
from model_aided_nav.tools.progress import Progress


def add_parser(subparsers):
    """Register the sub-command."""
    parser = subparsers.add_parser(
        'identify', help='fit the 3-DOF vehicle model and the propeller model to trial bags',
        description=__doc__ + ' The bags need actuators/joint_states and either simulator '
        'truth or a DVL (the DVL-aided navigation then gives the reference).')
    parser.add_argument('bags', nargs='+', metavar='BAG', help='trial bags to fit')
    parser.add_argument('--out', required=True, help='vehicle YAML to write')
    parser.add_argument('--vehicle', default='remus100',
                        help='prior vehicle file (name or path): rigid body, joints, priors')
    parser.add_argument('--validate', nargs='+', default=[], metavar='BAG',
                        help='held-out bags for the model error (default: --hold-out)')
    parser.add_argument('--hold-out', type=float, default=HOLD_OUT, metavar='FRACTION',
                        help='without --validate, the fraction of the fit bags left out of '
                        'the fit, in blocks spread over the trial, to validate it (0: in '
                        'sample)')
    parser.add_argument('--reference', default='auto', choices=REFERENCES,
                        help='water-relative velocity reference of the fit bags (auto: truth '
                        'if the bag has it; nav: the DVL-aided navigation minus a current '
                        'fitted from the headings; dvl: the same, current taken as zero); '
                        '--validate bags always use their best')
    parser.add_argument('--config', action='append', metavar='YAML',
                        help='navigation YAML for the DVL-aided reference run; '
                        'repeat to overlay files in order')
    parser.add_argument('--segment-s', type=float, default=20.0,
                        help='length of the output-error segments, s')
    parser.add_argument('--report', help='write the full fit report as JSON')
    parser.add_argument('--force', action='store_true', help='replace an existing --out')
    parser.set_defaults(func=run)


def run(args):
    """Identify, write, summarize."""
    if not args.segment_s > 0.5:
        raise ToolError('--segment-s must be above 0.5 s')
    if not 0.0 <= args.hold_out <= 0.5:
        raise ToolError(f'--hold-out must be within [0, 0.5], got {args.hold_out}')
    try:
        prior = load_vehicle(find('config/vehicles', args.vehicle))
        config = load_nav_config(args.config) if args.config else None
    except (ConfigError, ValueError) as err:
        raise ToolError(str(err)) from None
    progress = Progress('identify', 1.0)
    try:
        params, report = identify_bags(prior, args.bags, args.validate, args.reference,
                                       config, args.segment_s, progress.update,
                                       args.hold_out)
        write_vehicle(params, args.out, args.force)
    except (IdentificationError, ConfigError, FileExistsError) as err:
        raise ToolError(str(err)) from None
    finally:
        progress.close()
    if args.report:
        with open(args.report, 'w') as stream:
            json.dump(report, stream, indent=2)
    print_summary(args.out, report)
    return 0


def _axes(values, form='.4f', unit='m/s'):
    """``surge / sway / heave`` figures as the summary prints them."""
    return ' / '.join(f'{x:{form}}' for x in values) + f' {unit}'


def print_summary(out, report):
    """Print the fit in a few lines."""
    data = [d for d in report['data'] if 'left_out' not in d]
    print(f'{out}: fitted to {", ".join(d["bag"] for d in data if d["use"] == "fit")}'
          f' (reference {", ".join(sorted({d["reference"] for d in data}))})')
    for d in report['data']:
        if 'left_out' in d:
            print(f'  left out ({d["use"]}): {d["bag"]}: {d["left_out"]}')
    ex = report['excluded']
    print(f'  samples {ex["samples"]}, left out of the fit: {ex["angle_of_attack"]} above the '
          f'angle-of-attack limit, {ex["slow"]} too slow; '
          f'{report["segments"]["count"]} segments of {report["segments"]["length_s"]:.0f} s')
    flown = report['excitation']
    print(f'  flown: surge {flown["surge_m_s"][0]:.2f}-{flown["surge_m_s"][1]:.2f} m/s, turns '
          f'up to {flown["max_turn_rate_deg_s"]:.1f} deg/s ({100 * flown["turning_fraction"]:.0f}'
          f' % of the time), rudder {flown["rudder_deg"][0]:.1f} to '
          f'{flown["rudder_deg"][1]:.1f} deg')
    print(f'  {"parameter":36} {"prior":>10} {"fitted":>10} {"std err":>9}')
    for name, p in report['parameters'].items():
        mark = (f'  (on its {p["on_bound"]} bound)' if p['on_bound'] else
                '' if p['identified'] else '  (weak)')
        print(f'  {name:36} {p["prior"]:10.4g} {p["value"]:10.4g} {p["std_error"]:9.2g}{mark}')
    pm = report['propeller_model']
    print(f'  propeller model k_p {pm["k_p"]:.5g} ± {pm["std_error"]:.2g} m/s per rad/s')
    for row, r in report['residuals'].items():
        print(f'  {row:6} segment residual rms {r["rms"]:.4f}, mae {r["mae"]:.4f}')
    v = report['validation']
    yaw = ('no held-out stretch long enough for the open-loop yaw rate'
           if v['yaw_rate_mae_rad_s'] is None else
           f'yaw rate MAE {v["yaw_rate_mae_rad_s"]:.5f} rad/s ({v["yaw_rate_window_s"]:.0f}-s '
           'open-loop windows)')
    print(f'  validation ({v["held_out"]}): surge MAE {v["surge_mae_m_s"]:.4f} m/s, sway MAE '
          f'{v["sway_mae_m_s"]:.4f} m/s, {yaw}')
    if v['steady_rms_m_s'] is not None:
        print('  in steady flight: surge / sway / heave RMS ' + _axes(v['steady_rms_m_s']))
    if v['manoeuvre_rms_m_s'] is not None:
        where = ('the fit data: none held out' if v.get('manoeuvre_in_sample') else
                 f'{100 * v["manoeuvre_share"]:.0f} % of it')
        print(f'  in manoeuvres ({where}): surge / sway / heave RMS '
              + _axes(v['manoeuvre_rms_m_s']) + ' (Algorithm 1)')
        if v.get('manoeuvre_tau_s') is not None:
            print('    correlation time there: surge / sway / heave '
                  + _axes(v['manoeuvre_tau_s'], '.1f', 's'))
        for kind, k in v['manoeuvre_kinds'].items():
            if k['rms_m_s'] is not None:
                print(f'    {KINDS[kind]} alone ({100 * k["share"]:.0f} % of the flight, with '
                      f'the settle time): {_axes(k["rms_m_s"])}')
    if 'propeller_model_surge_mae_m_s' in v:
        print(f'  propeller model alone: surge MAE {v["propeller_model_surge_mae_m_s"]:.4f} m/s')
    for warning in report['warnings']:
        print(f'  warning: {warning}')
