"""Monte-Carlo consistency of the DVL + fix filter: 20 simulated missions, NEES and 1σ.

Each seed draws new sensor noise, IMU biases, DVL and compass errors and USBL fixes for the
first 3 minutes of ``hugin_dropout``; the filter starts from the sensors as on a vehicle. For
a consistent filter the run-averaged NEES of the 3-D position and the NED velocity is
χ²(3N)/N, so its mean lies inside the 95 % band of that distribution, and a circular
horizontal error lies within the horizontal 1σ bound 63 % of the time. The first 30 s (the
start-up transient, from a single fix and a compass) are left out.
"""

from concurrent.futures import ProcessPoolExecutor
import multiprocessing

import numpy as np
import pytest
from scipy.stats import chi2

from model_aided_nav.io.settings import NavConfig
from model_aided_nav.offline.evaluation import consistency
from model_aided_nav.offline.pipeline import run_offline
from model_aided_nav.sim.scenario import load_scenario
from model_aided_nav.sim.simulate import simulate

SEEDS = range(1, 21)
DURATION_S = 180.0
SETTLE_S = 30.0


def one_mission(seed, root):
    """Simulate and filter one seed; return its ``Consistency`` after the settling time."""
    bag, out = root / f'bag-{seed}', root / f'out-{seed}'
    simulate(load_scenario('hugin_dropout', duration_s=DURATION_S, seed=seed), bag)
    run_offline(bag, out, NavConfig())
    c = consistency(out)
    keep = c.t - c.t[0] >= SETTLE_S
    return c.t[keep] - c.t[0], c.nees_position[keep], c.nees_velocity[keep], \
        c.inside_1sigma[keep]


@pytest.fixture(scope='module')
def missions(tmp_path_factory):
    root = tmp_path_factory.mktemp('monte_carlo')
    # spawn, not fork: the ROS tests may have started DDS threads in this process.
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context('spawn')) as pool:
        runs = list(pool.map(one_mission, SEEDS, [root] * len(SEEDS)))
    n = min(len(r[0]) for r in runs)  # a common set of epochs
    return {name: np.array([r[i][:n] for r in runs])
            for i, name in enumerate(('t', 'nees_position', 'nees_velocity', 'inside'))}


@pytest.mark.parametrize('quantity', ['nees_position', 'nees_velocity'])
def test_average_nees_is_inside_the_95_percent_band(missions, quantity):
    n = len(SEEDS)
    low, high = chi2.ppf([0.025, 0.975], 3 * n) / n
    averaged = missions[quantity].mean(axis=0)  # over runs, per epoch
    inside = np.mean((averaged >= low) & (averaged <= high))
    print(f'{quantity}: mean {averaged.mean():.2f} in [{low:.2f}, {high:.2f}], '
          f'epochs inside the band {inside:.0%}')
    assert low <= averaged.mean() <= high


def test_horizontal_one_sigma_contains_the_error_60_to_75_percent(missions):
    fraction = missions['inside'].mean()
    print(f'horizontal error inside 1 sigma: {fraction:.0%}')
    assert 0.60 <= fraction <= 0.75
