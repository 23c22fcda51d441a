"""The aiding switch in the offline graph: the DVL fails for a minute without fixes and comes back.

``auto`` moves to the vehicle model when the DVL has been silent for ``timeout_s`` and back
after ``recover_samples`` good samples; ``both`` fuses the model throughout. Going over to
the model must not make the fused position jump: its steps between 10-Hz outputs, less the
distance the fused velocity explains, stay as small as before the switch. The returning DVL
does correct the position (the velocity error it reveals is correlated with the position
error built up on the model); that correction must bring the estimate closer to the truth.
"""

from pathlib import Path

import numpy as np
import pytest

import msg_adapters as ad
from model_aided_nav.io.bagio import BagReader
from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline import evaluation
from model_aided_nav.offline.pipeline import Outage, run_offline

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'
OUTAGES = [Outage('dvl', 60.0, 120.0), Outage('fix', 40.0, 160.0)]


def unexplained_steps(bag_path):
    """(t from the bag start, |Δp − v̄ Δt| horizontal) between consecutive nav/odometry."""
    with BagReader(bag_path) as bag:
        start = bag.start_ns * 1e-9
        states = [ad.nav_solution_from_odometry(r.msg) for r in bag.records(['nav/odometry'])]
        sources = [(r.t_recv_ns * 1e-9 - start, r.msg.data)
                   for r in bag.records(['aiding/source'])]
    t = np.array([s.t for s in states]) - start
    p = np.array([s.p_n[:2] for s in states])
    v = np.array([s.v_eb_n[:2] for s in states])
    step = np.linalg.norm(np.diff(p, axis=0) - 0.5 * (v[1:] + v[:-1]) * np.diff(t)[:, None],
                          axis=1)
    return t[1:], step, sources, start


@pytest.mark.parametrize('mode, model', [('auto', 'kinetic'), ('both', 'kinetic')])
def test_switching_to_the_model_and_back(tmp_path, mode, model):
    summary = run_offline(FIXTURE, tmp_path / 'out', NavConfig(), aiding=mode, outages=OUTAGES)
    t, step, sources, start = unexplained_steps(tmp_path / 'out')
    dvl = 'dvl' if mode == 'auto' else f'dvl+{model}'
    names = [s for _, s in sources]
    assert names == [model, dvl, model, dvl], sources
    (_, _), (_, _), (lost, _), (back, _) = sources
    assert 60.0 < lost <= 63.1  # the last DVL sample before 60 s, plus the 3-s timeout
    assert 124.0 <= back < 125.0  # five good samples after the DVL returns at 120 s

    before = step[(t > lost - 15.0) & (t < lost - 0.05)].max()
    after = step[(t >= lost - 0.05) & (t < lost + 2.0)].max()
    print(f'{mode}: unexplained step before the switch {before:.4f} m, after {after:.4f} m')
    assert after <= max(before, 0.02)

    track = evaluation.track(tmp_path / 'out')
    rel = track.t - start
    error_before = track.horizontal[np.searchsorted(rel, back) - 1]
    error_after = track.horizontal[np.searchsorted(rel, back + 5.0)]
    correction = step[(t >= back - 0.05) & (t < back + 2.0)].max()
    print(f'{mode}: DVL back: correction {correction:.3f} m, error {error_before:.3f} -> '
          f'{error_after:.3f} m')
    assert error_after < error_before
    forwarded = summary['switch']
    assert forwarded['model_forwarded'] > 0 and forwarded['dvl_lost'] == 1
