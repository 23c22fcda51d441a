"""``evaluate``: the DESIGN §9 JSON, windows from the run's outages, figures, clear errors."""

import json
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np

from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline import evaluation
from model_aided_nav.offline.pipeline import Outage, run_offline

FIXTURE = Path(__file__).resolve().parents[2] / 'bags' / 'hugin_3min'
TOOL = [sys.executable, '-m', 'model_aided_nav.tools.cli']
KEYS = {'max_m', 'rms_m', 'final_m', 'distance_m', 'within_1sigma', 'within_2sigma'}


def test_evaluate_writes_the_report_and_the_figures(tmp_path):
    run_offline(FIXTURE, tmp_path / 'auto', NavConfig(), aiding='auto',
                outages=[Outage('fix', 40.0, 160.0), Outage('dvl', 40.0, 200.0)])
    run_offline(FIXTURE, tmp_path / 'none', NavConfig(), aiding='none',
                outages=[Outage('fix', 40.0, 160.0)])
    result = subprocess.run([*TOOL, 'evaluate', str(tmp_path / 'auto'), '--json',
                             str(tmp_path / 'a.json'), '--plots', str(tmp_path / 'plots'),
                             '--window', 'late:100:160'], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / 'a.json').read_text())
    assert KEYS <= set(report['overall']) and report['seeded_from_truth'] is False
    assert set(report['windows']) == {'fix_outage', 'dvl_outage', 'late'}
    assert all(KEYS <= set(w) for w in report['windows'].values())
    window = report['windows']['fix_outage']
    assert abs(window['end_s'] - window['start_s'] - 120.0) < 0.5
    # The numbers are the track's: recompute the window's max from evaluation.track.
    track = evaluation.track(tmp_path / 'auto')
    start = track.t[0] + window['start_s']
    part = track.window(start, start + 120.0)
    assert abs(window['max_m'] - part.horizontal.max()) < 1e-9
    assert 150.0 < window['distance_m'] < 200.0  # 120 s at 1.5 m/s
    assert 0.0 <= window['within_1sigma'] <= window['within_2sigma'] <= 1.0
    assert report['current']['rms_error_m_s'] < 0.05
    for name in ('fig8_trajectory_error.png', 'fig7_current.png'):
        assert (tmp_path / 'plots' / name).stat().st_size > 20_000

    compare = subprocess.run([*TOOL, 'evaluate', str(tmp_path / 'auto'), '--compare',
                              str(tmp_path / 'none'), '--json', str(tmp_path / 'c.json')],
                             capture_output=True, text=True)
    assert compare.returncode == 0, compare.stderr
    runs = json.loads((tmp_path / 'c.json').read_text())['runs']
    assert [r['aiding'] for r in runs] == ['auto', 'none']
    auto, none = (r['windows']['fix_outage']['max_m'] for r in runs)
    assert none > 5.0 * auto  # the model keeps what the free INS loses
    assert 'fix_outage' in compare.stdout and 'none' in compare.stdout
    assert np.isfinite(auto)
    # Rows by bag name; the free INS estimated no current: no current row, null in the JSON.
    rows = [line.split()[0] for line in compare.stdout.splitlines()[1:] if line.strip()]
    assert set(rows) - {'wrote'} == {'auto', 'none'}
    assert 'auto         current RMS error' in compare.stdout
    assert 'none         current' not in compare.stdout
    assert runs[1]['current']['rms_error_m_s'] is None

    labelled = subprocess.run([*TOOL, 'evaluate', str(tmp_path / 'auto'), str(tmp_path / 'none'),
                               '--label', 'model', '--label', 'free'],
                              capture_output=True, text=True)
    assert labelled.returncode == 0, labelled.stderr
    assert {line.split()[0] for line in labelled.stdout.splitlines()[1:]} == {'model', 'free'}
    for args, message in ((['--label', 'one'], '--label: 1 given for 2 bags'),
                          (['--json', str(tmp_path)], 'expected a file in an existing folder'),
                          (['--json', str(tmp_path / 'no' / 'x.json')], 'existing folder')):
        bad = subprocess.run([*TOOL, 'evaluate', str(tmp_path / 'auto'), str(tmp_path / 'none'),
                              *args], capture_output=True, text=True)
        assert bad.returncode == 1 and message in bad.stderr, bad.stderr
        assert len(bad.stderr.strip().splitlines()) == 1


def test_evaluate_without_truth_names_the_topic(tmp_path):
    result = subprocess.run([*TOOL, 'evaluate', str(FIXTURE), '--json', str(tmp_path / 'x')],
                            capture_output=True, text=True)
    assert result.returncode != 0
    assert 'nav/fix' in result.stderr and not (tmp_path / 'x').exists()


def test_the_truth_is_read_from_the_bag_the_run_read(tmp_path):
    """``run`` does not copy the truth; ``evaluate`` finds it in the source bag, or says so."""
    source = tmp_path / 'in'
    shutil.copytree(FIXTURE, source)
    summary = run_offline(source, tmp_path / 'out', NavConfig(), aiding='dvl')
    assert not any(topic.startswith('sim/') for topic in summary['counts'])
    assert evaluation.truth_of(tmp_path / 'out') == source.resolve()
    assert evaluation.truth_of(FIXTURE) == FIXTURE  # a bag that holds the truth is its own
    track = evaluation.track(tmp_path / 'out')
    assert track.horizontal[-1] < 1.0  # from the first fix (2.4 m off) to DVL-aided
    np.testing.assert_array_equal(evaluation.track(tmp_path / 'out', FIXTURE).error_ned,
                                  track.error_ned)

    shutil.rmtree(source)
    result = subprocess.run([*TOOL, 'evaluate', str(tmp_path / 'out')], capture_output=True,
                            text=True)
    assert result.returncode == 1 and str(source.resolve()) in result.stderr
    assert 'give the truth bag' in result.stderr
    given = subprocess.run([*TOOL, 'evaluate', str(tmp_path / 'out'), '--truth', str(FIXTURE)],
                           capture_output=True, text=True)
    assert given.returncode == 0, given.stderr
