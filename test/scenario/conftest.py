"""Scenario fixtures: bags simulated on demand into a session temp folder, cached by content."""

import hashlib
import json
import time

import pytest

from model_aided_nav.core.config import override
from model_aided_nav.sim.scenario import load_scenario
from model_aided_nav.sim.simulate import simulate

GENERATED = {}


@pytest.fixture(scope='session')
def simulated(tmp_path_factory):
    """``simulated(name, duration_s=None, **overrides) -> (path, scenario, seconds)``."""
    root = tmp_path_factory.mktemp('bags')

    def make(name, duration_s=None, **overrides):
        key = hashlib.sha1(json.dumps([name, duration_s, overrides], sort_keys=True)
                           .encode()).hexdigest()[:12]
        if key not in GENERATED:
            scenario = override(load_scenario(name, duration_s=duration_s), overrides)
            path = root / f'{name}-{key}'
            start = time.monotonic()
            simulate(scenario, path)
            GENERATED[key] = (path, scenario, time.monotonic() - start)
        return GENERATED[key]
    return make
