"""The gates' χ² quantile against scipy's, which the vehicle side no longer imports."""

import math
import subprocess
import sys

import pytest
from scipy.stats import chi2

from model_aided_nav.core.chi_square import quantile

PROBABILITIES = (1e-9, 1e-6, 0.01, 0.3, 0.5, 0.9, 0.95, 0.99, 0.997, 0.999, 0.9999, 0.99999,
                 1.0 - 1e-7, 1.0 - 1e-12)


@pytest.mark.parametrize('dof', [0.5, 1, 2, 3, 4, 5, 6, 9, 15, 30, 100, 400])
def test_quantile_matches_scipy_to_the_last_digits(dof):
    for p in PROBABILITIES:
        assert quantile(p, dof) == pytest.approx(chi2.ppf(p, dof), rel=1e-13, abs=0.0), p


def test_ends_and_bad_arguments():
    assert quantile(1.0, 3) == math.inf  # a gate of probability 1 never rejects
    assert quantile(0.0, 3) == 0.0
    for p, dof in [(1.5, 3), (-0.1, 3), (math.nan, 3), (0.9, 0), (0.9, -1)]:
        with pytest.raises(ValueError):
            quantile(p, dof)


def test_the_vehicle_side_starts_without_scipy():
    # scipy.stats alone took ~1.6 s to import, in every node and offline run.
    modules = ['model_aided_nav.tools.cli', 'model_aided_nav.offline.pipeline'] + [
        f'model_aided_nav.nodes.{n}' for n in (
            'fusion_node', 'ins_node', 'vehicle_model_node', 'surge_estimator_node',
            'aiding_switch_node', 'nav_bringup')]
    code = ''.join(f'import {m}\n' for m in modules) + \
        "import sys\nprint(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))"
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == '[]'
