"""The committed bags are exactly what their README command regenerates."""

import re
from pathlib import Path

import pytest

from model_aided_nav.bagio import BagReader
from model_aided_nav.sim.scenario import load_scenario
from model_aided_nav.sim.simulate import simulate

BAGS = Path(__file__).resolve().parents[2] / 'bags'
COMMAND = re.compile(r'`model-aided-nav simulate (\w+) --duration (\d+) --compress '
                     r'--out bags/(\w+)`')


def messages(path):
    with BagReader(path) as bag:
        return bag.custom_data, [(r.topic, r.t_recv_ns, bag.typestore.serialize_cdr(
            r.msg, r.msg.__msgtype__)) for r in bag.records(list(bag.topics))]


def commands():
    return COMMAND.findall((BAGS / 'README.md').read_text())


def test_every_committed_bag_has_a_command_and_the_total_is_small():
    listed = {name for _, _, name in commands()}
    present = {p.name for p in BAGS.iterdir() if p.is_dir()}
    assert listed == present
    total = sum(f.stat().st_size for f in BAGS.rglob('*') if f.is_file())
    assert total < 20e6


@pytest.mark.parametrize('scenario, duration, name', commands())
def test_committed_bag_is_regenerated_exactly(tmp_path, scenario, duration, name):
    out = tmp_path / name
    simulate(load_scenario(scenario, duration_s=float(duration)), out, compress=True)
    assert messages(out) == messages(BAGS / name)
