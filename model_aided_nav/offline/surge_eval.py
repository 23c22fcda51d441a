"""Surge estimators on held-out bags: the DL paper's Tables 2-3 and Fig. 12 (numpy only).

For each bag: the propeller model (eq. 15, the vehicle file's k_p), the kinetic 3-DOF model
(integrated along each valid stretch with the measured yaw rate, as vehicle_model_node runs
it) and each network, against the reference surge, on the grid times where every estimator
has an output. MAE (eq. 18) and MAPE (eq. 19). Optionally the DL paper's plain dead reckoning
(eq. 5) over a window: each estimator's surge ``[u, 0, 0]`` rotated by the reference attitude
and integrated from the true position at the window's start, without a current.
"""

from dataclasses import replace

import numpy as np

from model_aided_nav.core import earth, frames
from model_aided_nav.core import identification as ident
from model_aided_nav.core.surge_net import FeatureSpec, SurgeNetError
from model_aided_nav.core.vehicle import KineticModel, TRANSLATION
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.offline import evaluation, surge_data

MIN_MAPE_SURGE_M_S = 0.1  # MAPE leaves out references slower than this (it would divide by ~0)


def kinetic_surge(vehicle, series, t):
    """Integrate the kinetic model over each valid run of ``series``; its surge at ``t``."""
    model = KineticModel(vehicle)
    u = np.full(len(series.t), np.nan)
    for a, b, data in ident.whole_runs(series):
        u[a:b] = ident.simulate(model, data, TRANSLATION)[:, 0, 0]
    i = np.clip(np.searchsorted(series.t, t), 1, len(series.t) - 1)
    return np.where(np.isfinite(u[i]) & np.isfinite(u[i - 1]),
                    np.interp(t, series.t, np.nan_to_num(u)), np.nan)


def scores(predicted, reference):
    """MAE (m/s) and MAPE (%) of one estimator."""
    e = predicted - reference
    fast = np.abs(reference) >= MIN_MAPE_SURGE_M_S
    return {'mae_m_s': float(np.mean(np.abs(e))),
            'mape_pct': float(100.0 * np.mean(np.abs(e[fast] / reference[fast]))),
            'samples': int(len(e))}


def dead_reckoning(bag, mission, surge, window):
    """Eq. (5) over ``window`` (s from the bag start): max and final horizontal error.

    ``surge`` (K,) on the mission's grid; a missing output holds the last one.
    """
    t_fix, geo, _ = evaluation.read_fixes(bag, 'sim/ground_truth_fix')
    if not len(t_fix):
        raise ValueError(f'{bag}: dead reckoning is scored against sim/ground_truth_fix, '
                         'which the bag does not have')
    datum = earth.Datum(*geo[0])
    truth = earth.geodetic_to_ned(geo[:, 0], geo[:, 1], geo[:, 2], datum)
    with BagReader(bag) as reader:
        t = mission.t - reader.start_ns * 1e-9
    k = np.flatnonzero((t >= window[0]) & (t <= window[1]))
    if len(k) < 2:
        raise ValueError(f'{bag}: the dead-reckoning window {window} s is outside the bag')
    true_ne = np.column_stack([np.interp(mission.t[k], t_fix, truth[:, i]) for i in (0, 1)])
    u = surge[k].copy()
    for i in range(1, len(u)):  # hold the last output across a gap
        if not np.isfinite(u[i]):
            u[i] = u[i - 1]
    e = mission.euler[k]
    v_n = frames.euler_to_rotmat(e[:, 0], e[:, 1], e[:, 2])[:, :2, 0] * np.nan_to_num(u)[:, None]
    dt = np.diff(mission.t[k])[:, None]
    p = true_ne[0] + np.vstack([np.zeros(2), np.cumsum(0.5 * (v_n[1:] + v_n[:-1]) * dt,
                                                       axis=0)])
    err = np.linalg.norm(p - true_ne, axis=1)
    return {'max_m': float(err.max()), 'final_m': float(err[-1]),
            'window_s': [float(t[k[0]]), float(t[k[-1]])]}


def evaluate_bag(bag, vehicle, nets, reference='auto', config=None, kinetic=True,
                 dead_reckon=None):
    """Scores and series of one bag: ``{'estimators': {name: scores}, 't', 'reference', …}``.

    ``nets`` maps a label to a ``SurgeNet``. Every network must share one rate (their grids
    are compared sample by sample). ``dead_reckon`` = (t0, t1) s adds each estimator's
    eq. (5) errors over that window as ``dead_reckoning``.
    """
    rates = {net.rate_hz for net in nets.values()}
    if len(rates) > 1:
        raise ValueError(f'the networks have different rates {sorted(rates)} Hz: evaluate '
                         'them separately')
    rate = rates.pop() if rates else 1.0
    spec = FeatureSpec.of_vehicle(vehicle, 1.0)  # û with k_p = 1: each scales it to its own
    for label, net in nets.items():
        if net.features != tuple(spec.names):
            raise SurgeNetError(f'{label} was trained on features {list(net.features)}; '
                                f'vehicle {vehicle.name} gives {list(spec.names)}')
    sampler = surge_data.DEFAULT_SAMPLER if config is None else config.surge_estimator.sampler
    base = surge_data.read_mission(bag, vehicle, spec, rate, reference, config, sampler)
    predictions = {}
    if vehicle.model.propeller_gain is not None:
        predictions['propeller model'] = vehicle.model.propeller_gain * base.X[:, 0]
    if kinetic and vehicle.identification:
        predictions['kinetic model'] = kinetic_surge(vehicle, base.series, base.t)
    for label, net in nets.items():
        X = base.X.copy()
        X[:, 0] *= net.metadata['propeller_gain']  # the û its training used
        ends, windows, _ = surge_data.windows(replace(base, X=X), net.window)
        u = np.full(len(base.t), np.nan)
        if len(ends):
            u[ends] = net.forward(windows)
        predictions[label] = u
    keep = np.isfinite(base.y) & np.all([np.isfinite(p) for p in predictions.values()], axis=0)
    if not np.any(keep):
        raise ValueError(f'{bag}: no grid time where every estimator has an output')
    out = {'bag': str(bag), 'reference_kind': base.reference, 't': base.t[keep] - base.t[0],
           'reference': base.y[keep],
           'predicted': {k: p[keep] for k, p in predictions.items()},
           'estimators': {k: scores(p[keep], base.y[keep]) for k, p in predictions.items()}}
    if dead_reckon is not None:
        out['dead_reckoning'] = {k: dead_reckoning(bag, base, p, dead_reckon)
                                 for k, p in {'reference': base.y, **predictions}.items()}
    return out
