"""``model-aided-nav bench --quick`` runs end to end and writes complete, valid JSON.

A smoke test only: the numbers are the machine's (no time is asserted), but each part must
have measured something.
"""

import json
import math
import os
import subprocess
import sys

from model_aided_nav.offline.bench import MODES
from model_aided_nav.tools.graph_bench import EXTRA_NODES, GRAPH_NODES


def test_quick_bench_writes_every_part(tmp_path):
    out = tmp_path / 'bench.json'
    exe = os.path.join(os.path.dirname(sys.executable), 'model-aided-nav')
    done = subprocess.run([exe, 'bench', '--quick', '--json', str(out)], capture_output=True,
                          text=True, timeout=900)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert 'real time' in done.stdout and 'IMU -> ins/odometry latency' in done.stdout
    result = json.loads(out.read_text())
    assert result['machine']['cores'] >= 1 and result['machine']['cpu']
    for mode in MODES:
        assert result['throughput'][mode]['x_real_time'] > 0.0
    profile = result['profile']
    assert math.isclose(sum(profile['seconds'].values()), profile['wall_s'], rel_tol=1e-9)
    assert profile['seconds']['strapdown (RK4)'] > 0.0
    assert profile['imu_steps'] > 2000  # 30 s at 100 Hz
    io = result['io_only']
    assert io['messages_read'] > 3000 and io['messages_written'] > 300
    assert io['read_s'] > 0.0 and io['write_s'] > 0.0 and io['x_real_time'] > 0.0
    for name, cost in result['per_call'].items():
        assert 0.0 < cost['median_us'] <= cost['p99_us'], name
    assert {f'network forward: {a}' for a in ('mlp', 'lstm', 'cnn', 'clstm')} <= \
        set(result['per_call'])
    setups = [(g['clock_hz'], g['bringup']) for g in result['graph']]
    assert setups == [(0.0, False), (0.0, True), (100.0, False)]  # vehicle x2, sim time
    for graph in result['graph']:
        processes = ['nav_bringup'] if graph['bringup'] else [*GRAPH_NODES, *EXTRA_NODES]
        assert set(graph['cpu_percent_of_one_core']) == {*processes, 'total'}
        assert graph['exit_codes'] == {name: 0 for name in processes}
        assert all(v > 0.0 for v in graph['cpu_percent_of_one_core'].values())
        assert all(v > 10.0 for v in graph['rss_mb'].values())  # MB: a live Python process
        latency = graph['imu_to_ins_odometry_latency_ms']
        assert latency['matched'] > 500 and 0.0 < latency['median'] <= latency['p99']
