"""The bench's offline throughput: repeats go round the modes (numbers are never asserted)."""

from model_aided_nav.offline import bench


def test_repeats_go_round_the_modes_and_report_the_median(monkeypatch):
    order = []

    def run(bag, work, mode, seconds):
        order.append(mode)
        return float(len(order))
    monkeypatch.setattr(bench, '_run', run)
    monkeypatch.setattr(bench, 'bag_seconds', lambda bag: 100.0)
    lines = []
    result = bench.throughput('bag', 'work', modes=('dvl', 'auto'), repeat=3,
                              report=lines.append)
    assert order == ['dvl', 'auto'] * 3
    assert result['dvl']['wall_s'] == [1.0, 3.0, 5.0] and result['dvl']['median_wall_s'] == 3.0
    assert result['auto']['x_real_time'] == 100.0 / 4.0
    assert len(lines) == 2 and lines[0].split()[0] == 'dvl'
