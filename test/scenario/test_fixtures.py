"""The committed bags are what their README command regenerates."""

import re
from pathlib import Path

import numpy as np
import pytest

from model_aided_nav.io.bagio import BagReader
from model_aided_nav.sim.scenario import load_scenario
from model_aided_nav.sim.simulate import simulate

BAGS = Path(__file__).resolve().parents[2] / 'bags'
COMMAND = re.compile(r'`model-aided-nav simulate (\w+) --duration (\d+) --compress '
                     r'--out bags/(\w+)`')


def values(msg, exact, floats):
    """Append a message's fields in order: floats to ``floats``, everything else to ``exact``."""
    for name in msg.__dataclass_fields__:
        field = getattr(msg, name)
        for v in field if isinstance(field, list) else [field]:
            if hasattr(v, '__dataclass_fields__'):
                values(v, exact, floats)
            elif isinstance(v, np.ndarray):
                (floats if v.dtype.kind == 'f' else exact).extend(v.ravel().tolist())
            else:
                (floats if isinstance(v, float) else exact).append(v)


def messages(path):
    """Return the custom data, each message's topic, time and other fields, and all floats."""
    with BagReader(path) as bag:
        listed, floats = [], []
        for r in bag.records(list(bag.topics)):
            exact = [r.topic, r.t_recv_ns, r.msg.__msgtype__]
            values(r.msg, exact, floats)
            listed.append(exact)
        return bag.custom_data, listed, np.array(floats)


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
    """Every message, stamp and integer as committed; floats to the last few bits.

    Not byte for byte: numpy picks the kernels of its vectorized float64 functions by CPU
    (AVX-512 ones where there are), and they differ in the last bits. The committed bags were
    made on an Intel Xeon, and regenerate byte for byte there; on an AMD EPYC with AVX2 only,
    93 % of hugin_3min's messages came out different, by at most 1.2e-10 Pa of 4e5 in pressure
    and 1.4e-14 deg in a fix (2026-12-17, the code of 2026-12-16 and of 2026-12-17 alike). On
    one machine the simulator is bit-exact (test_simulator's same-seed test).
    """
    out = tmp_path / name
    simulate(load_scenario(scenario, duration_s=float(duration)), out, compress=True)
    custom, listed, floats = messages(out)
    custom_0, listed_0, floats_0 = messages(BAGS / name)
    assert custom == custom_0 and listed == listed_0
    np.testing.assert_allclose(floats, floats_0, rtol=1e-12, atol=1e-12)
