"""Scenario fixtures: bags simulated on demand into a session temp folder, cached by content."""

import fcntl
import hashlib
import json
import os
from pathlib import Path
import shutil
import time

import pytest

from model_aided_nav.core.config import override
from model_aided_nav.sim.scenario import load_scenario
from model_aided_nav.sim.simulate import simulate

GENERATED = {}


@pytest.fixture(scope='session')
def simulated(tmp_path_factory):
    """``simulated(name, duration_s=None, **overrides) -> (path, scenario, seconds)``.

    Under pytest-xdist the workers share one folder: a bag that another worker simulates is
    waited for (a file lock per bag), not simulated twice. ``seconds`` is the simulation's
    time, whoever ran it.
    """
    base = tmp_path_factory.getbasetemp()
    root = (base.parent if os.environ.get('PYTEST_XDIST_WORKER') else base) / 'bags'
    root.mkdir(exist_ok=True)

    def make(name, duration_s=None, **overrides):
        key = hashlib.sha1(json.dumps([name, duration_s, overrides], sort_keys=True)
                           .encode()).hexdigest()[:12]
        if key not in GENERATED:
            scenario = override(load_scenario(name, duration_s=duration_s), overrides)
            path, done = root / f'{name}-{key}', root / f'{name}-{key}.seconds'
            with open(root / f'{name}-{key}.lock', 'w') as lock:
                fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
                if not done.exists():  # a worker that failed part-way left no mark
                    shutil.rmtree(path, ignore_errors=True)
                    start = time.monotonic()
                    simulate(scenario, path)
                    done.write_text(f'{time.monotonic() - start}\n')
            GENERATED[key] = (path, scenario, float(done.read_text()))
        return GENERATED[key]
    return make


FOREIGN = [Path(os.environ['MODEL_AIDED_NAV_FOREIGN'])] if 'MODEL_AIDED_NAV_FOREIGN' in \
    os.environ else [Path(__file__).resolve().parents[3] / 'shared' / 'foreign',
                     Path('/work/shared/foreign')]
"""Where the bags from outside the project are: beside the checkout (``../shared/foreign``),
or the workspace's when the checkout is a clone elsewhere; ``MODEL_AIDED_NAV_FOREIGN``
overrides. They are read in place, never copied into the repository."""


@pytest.fixture(scope='session')
def foreign():
    """``foreign('lauv/lauv_train_5min.mcap') -> Path``; skips when the data is not here."""
    def find(relative):
        for root in FOREIGN:
            if (root / relative).exists():
                return root / relative
        pytest.skip(f'foreign data {relative} not found in {[str(r) for r in FOREIGN]}')
    return find
