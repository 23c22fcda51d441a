"""From trial bags to a vehicle file: read, fit, validate, write (``model-aided-nav identify``).

``identify_bags`` returns the fitted ``VehicleParams`` (the prior file with fitted coefficients,
the propeller model's ``k_p``, the model's error in steady flight ``sigma_m_s`` and in
Algorithm 1's manoeuvres ``manoeuvre_sigma_m_s``, and the actuator ranges it was identified
over in its ``model`` section, and an ``identification`` summary) and the full report.
``write_vehicle`` writes it as YAML; ``load_vehicle`` reads it back.
"""

from dataclasses import replace
import datetime
import os

import numpy as np
import yaml

from model_aided_nav.core import identification as ident
from model_aided_nav.core.config import to_mapping
from model_aided_nav.core.identification import IdentificationError
from model_aided_nav.offline import trials


def _ranges(series):
    flying, _ = ident.in_flight(series)
    shafts = np.concatenate([s.shafts[s.valid] for s in flying])
    rudder = np.concatenate([s.rudder[s.valid] for s in flying])
    return ((float(shafts.min()), float(shafts.max())),
            (float(rudder.min()), float(rudder.max())))


HOLD_OUT = 0.25  # default fraction of the fit bags held out for validation


def identify_bags(prior, bags, validate_bags=(), reference='auto', config=None,
                  segment_s=20.0, progress=None, hold_out=HOLD_OUT):
    """Fit ``prior`` to ``bags``; validate on ``validate_bags``, else on held-out blocks.

    Without ``validate_bags``, ``hold_out`` of the fit bags' flight, in blocks spread over the
    trial (``identification.hold_out``), is left out of the fit and validates it; 0, or
    bags too short to split, validate in sample (and a warning says so).

    ``reference`` chooses the fit bags' water-velocity reference (``trials.REFERENCES``);
    held-out bags use the best they have (``auto``). The bags are one trial: with ``nav``
    one current is fitted from all of those flown in the same water (``trials.read_trial``;
    a bag of another day gets its own), so short runs on one or two headings each can still
    be used. A bag that cannot give data (no usable actuators, no DVL nor truth) is left out
    with the reason, in the report and the vehicle file, as long as one fit bag remains.
    Every bag goes onto one grid, the longest of their actuator intervals: real logs' stamps
    jitter by milliseconds.
    """
    # Fit and held-out bags are one trial: with ``nav``, one current per water period.
    trial, left = trials.read_trial([*bags, *validate_bags], prior,
                                    [reference] * len(bags) + ['auto'] * len(validate_bags),
                                    config)
    fitting = {str(p) for p in bags}
    fit = [item for item in trial if str(item[0]) in fitting]
    held = [item for item in trial if str(item[0]) not in fitting]
    left_out = [{'bag': str(p), 'use': 'fit' if str(p) in fitting else 'validation',
                 'left_out': why} for p, why in left]
    if progress is not None:
        progress(0.3)
    if not fit:
        raise IdentificationError('no fit bag gives data: ' + '; '.join(
            d['left_out'] for d in left_out if d['use'] == 'fit'))
    dt = max(trials.actuator_interval(streams) for _, streams, _ in fit + held)

    def series_of(items, what):
        out, used = [], []
        for path, streams, ref in items:
            series = trials.to_series(streams, path, dt)
            out.append(series)
            used.append({'bag': str(path), 'reference': ref, 'use': what,
                         'samples': int(series.valid.sum()), 'duration_s': float(
                             series.t[-1] - series.t[0]),
                         'rejected_actuator_messages': streams.rejected_actuators})
            if ref == 'nav':  # the constant current fitted from the headings flown there
                used[-1]['current_ne_m_s'] = [float(c) for c in streams.current_n[0, :2]]
        return out, used

    train, data = series_of(fit, 'fit')
    everything = train
    split_warning = []
    if held:  # held-out bags are judged against the best reference they have (truth if simulated)
        held_out, data_val = series_of(held, 'validation')
        how = 'held-out bags'
    else:
        train_part, held_out, blocks = ident.hold_out(train, hold_out, segment_s)
        data_val = []
        if held_out:
            train = train_part
            shortest, longest = min(blocks), max(blocks)
            span = (f'{shortest:.0f}' if round(shortest) == round(longest) else
                    f'{shortest:.0f}-{longest:.0f}')
            how = f'{100 * hold_out:.0f} % of the fit bags held out, in blocks of {span} s'
        else:
            held_out, how = train, 'in sample'
            if hold_out > 0.0:
                split_warning.append(
                    'validation is in sample: the fit bags are too short to hold out '
                    f'{100 * hold_out:.0f} % in blocks of {min(blocks):.0f} s; give --validate '
                    'bags')
    data_val += left_out
    refit = train is not everything  # blocks of the fit bags were held out
    share = 0.45 if refit else 0.6

    def fitted(series, at=0.3):
        step = None if progress is None else lambda f: progress(at + share * f)
        params, report = ident.identify(prior, series, segment_s, progress=step)
        k_p, k_p_se = ident.propeller_gain(series)
        propeller_range, rudder_range = _ranges(series)
        return replace(params, model=replace(
            params.model, propeller_gain=k_p, propeller_range_rad_s=propeller_range,
            rudder_range_rad=rudder_range)), report, k_p_se

    params, report, k_p_se = fitted(train)
    algorithm_1 = None if config is None else config.fusion.model
    validation = ident.validate(params, held_out, segment_s, algorithm_1)
    validation['in_sample'] = how == 'in sample'
    if refit:
        # The held-out blocks measured the error of a model fitted without them; the shipped
        # model is fitted afresh on all the data (what --hold-out 0 gives) and keeps that
        # error. Started from the partial fit instead, it ends in another local minimum: on
        # speed_steps_alr, 87 m against 66 m through alr_dvl_denied's DVL outage.
        params, report, k_p_se = fitted(everything, at=0.3 + share)
        how += '; the shipped model refitted on all of it'
    validation['held_out'] = how
    report['warnings'] += split_warning
    k_p = params.model.propeller_gain
    # The model's error in steady flight is what the filter weighs it with; in Algorithm 1's
    # manoeuvres (turns, speed steps, depth changes), what it inflates to. On REMUS's
    # speed_steps, held out, the two are 0.3 and 4.9 mm/s in surge; one figure for both, 2.9.
    sigma = validation['steady_rms_m_s'] or (validation['surge_rms_m_s'],
                                             validation['sway_rms_m_s'],
                                             validation['heave_rms_m_s'])
    manoeuvre_sigma, manoeuvre_tau = validation['manoeuvre_rms_m_s'], validation['manoeuvre_tau_s']
    validation['manoeuvre_in_sample'] = False
    if not validation['turn_share'] and not validation['in_sample']:
        # Held-out blocks that miss every turn (a trial whose turns recur with its blocks'
        # period) would leave the sway error of turns out: the shipped model's error in the
        # manoeuvres of all the fit data, said so.
        in_sample = ident.validate(params, everything, segment_s, algorithm_1)
        manoeuvre_sigma, manoeuvre_tau = in_sample['manoeuvre_rms_m_s'], \
            in_sample['manoeuvre_tau_s']
        if manoeuvre_sigma is not None:
            validation.update(manoeuvre_rms_m_s=manoeuvre_sigma, manoeuvre_in_sample=True,
                              manoeuvre_kinds=in_sample['manoeuvre_kinds'],
                              manoeuvre_tau_s=manoeuvre_tau)
            report['warnings'].append(
                'the held-out data hold no turn: the error in manoeuvres (Algorithm 1) is '
                'measured in sample, on the fit data')
    report['warnings'] += pooled_warnings(validation)
    params = replace(params, model=replace(
        params.model, sigma_m_s=tuple(sigma),
        manoeuvre_sigma_m_s=None if manoeuvre_sigma is None else tuple(manoeuvre_sigma),
        manoeuvre_tau_s=None if manoeuvre_tau is None else tuple(manoeuvre_tau)))
    report.update({'propeller_model': {'k_p': k_p, 'std_error': k_p_se},
                   'validation': validation, 'data': data + data_val,
                   'prior': prior.name,
                   'date_utc': datetime.datetime.now(datetime.timezone.utc).isoformat(
                       timespec='seconds')})
    summary = {'date_utc': report['date_utc'], 'prior': prior.name,
               'bags': [d['bag'] for d in data], 'reference': sorted({d['reference']
                                                                      for d in data}),
               'left_out': {d['bag']: d['left_out'] for d in left_out},
               'standard_errors': {k: v['std_error'] for k, v in report['parameters'].items()},
               'propeller_gain_std_error': k_p_se,
               'validation': {k: validation[k] for k in ('surge_mae_m_s', 'sway_mae_m_s',
                                                         'yaw_rate_mae_rad_s', 'in_sample',
                                                         'held_out')},
               'warnings': list(report['warnings'])}
    if progress is not None:
        progress(1.0)
    return replace(params, identification=summary), report


AXES = ('surge', 'sway', 'heave')
KINDS = {'turn': 'turns', 'speed_step': 'speed steps', 'pitch': 'pitched flight'}
POOLED_RATIO = 1.5
"""A kind of manoeuvre whose error exceeds the pooled one by this factor is warned of."""


def pooled_warnings(validation):
    """Warn where one kind of manoeuvre's error is well above the pooled figure that ships.

    The vehicle file holds one error for all of Algorithm 1's manoeuvres, and the fusion
    inflates to it in each: a kind whose own error is larger (on the LAUV's trial, the turns'
    sway: 3.2 mm/s against 1.76 pooled) is weighted with less error than it was measured to
    have.
    """
    pooled = validation.get('manoeuvre_rms_m_s')
    if pooled is None:
        return []
    out = []
    for kind, k in validation['manoeuvre_kinds'].items():
        if k['rms_m_s'] is None:
            continue
        for axis, own, all_kinds in zip(AXES, k['rms_m_s'], pooled, strict=True):
            if all_kinds > 0.0 and own > POOLED_RATIO * all_kinds:
                out.append(f"in {KINDS[kind]} the model's {axis} error is "
                           f'{1000 * own:.2f} mm/s RMS, {own / all_kinds:.1f}x the '
                           f'{1000 * all_kinds:.2f} mm/s of all manoeuvres, which the vehicle '
                           'file gives the filter for every kind of manoeuvre')
    return out


def write_vehicle(params, path, force=False):
    """Write ``params`` as a vehicle YAML (atomically; refuses to overwrite unless ``force``)."""
    if os.path.exists(path) and not force:
        raise FileExistsError(f'{path} exists (pass --force to replace it)')
    header = ('# Vehicle file written by `model-aided-nav identify` '
              f"({params.identification.get('date_utc', '')}).\n"
              "# Fitted coefficients replace the prior's; identification: holds their "
              'standard errors.\n# Units as in config/vehicles/remus100.yaml (SI, radians).\n')
    text = header + yaml.safe_dump(to_mapping(params), sort_keys=False)
    tmp = f'{path}.partial'
    with open(tmp, 'w') as stream:
        stream.write(text)
    os.replace(tmp, path)
