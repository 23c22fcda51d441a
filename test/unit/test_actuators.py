"""``ActuatorHold``: partial actuator samples completed from the latest values held."""

import math

import numpy as np

from model_aided_nav.core.actuators import ActuatorHold
from model_aided_nav.core.types import ActuatorSample


def sample(t, **values):
    return ActuatorSample(t=t, values=values)


def test_a_part_is_completed_from_the_latest_values_within_the_hold():
    hold = ActuatorHold(('propeller', 'rudder'), max_age_s=0.5)
    assert hold(sample(0.0, rudder=0.1)) is None  # no propeller seen yet
    whole = sample(0.1, propeller=150.0, rudder=0.2)
    assert hold(whole) is whole
    assert hold(sample(0.2, rudder=0.3)).values == {'rudder': 0.3, 'propeller': 150.0}
    assert hold(sample(0.25, propeller=151.0)).values == {'propeller': 151.0, 'rudder': 0.3}
    # an older part does not replace a newer value, and is completed from it
    assert hold(sample(0.15, rudder=9.0)).values == {'rudder': 9.0, 'propeller': 151.0}
    assert hold(sample(0.3, propeller=152.0)).values['rudder'] == 0.3
    assert hold(sample(0.9, propeller=153.0)) is None  # the rudder held is 0.6 s old
    assert hold(sample(math.nan, propeller=1.0)) is None
    assert hold(sample(0.95, rudder=0.4)).values == {'rudder': 0.4, 'propeller': 153.0}
    assert (hold.completed, hold.incomplete) == (5, 3) and hold.lacking == ('rudder',)


def test_other_actuators_pass_through_and_are_not_required():
    hold = ActuatorHold(('propeller',))
    out = hold(sample(1.0, propeller=100.0, stern_plane=-0.1))
    assert out.values == {'propeller': 100.0, 'stern_plane': -0.1}
    out = hold(sample(1.1, stern_plane=-0.2))
    assert out.values == {'propeller': 100.0, 'stern_plane': -0.2}
    assert np.isclose(out.t, 1.1)


def test_a_non_finite_actuator_is_missing_and_counted():
    hold = ActuatorHold(('propeller', 'rudder'), max_age_s=0.5)
    assert hold(sample(0.0, propeller=150.0, rudder=0.1)) is not None
    fins_out = ActuatorSample(t=0.1, values={'propeller': 151.0}, non_finite=('rudder',))
    assert hold(fins_out).values == {'propeller': 151.0, 'rudder': 0.1}
    unneeded = ActuatorSample(t=0.2, values={'propeller': 152.0, 'rudder': 0.2},
                              non_finite=('stern_plane',))
    assert hold(unneeded) is unneeded
    fins_out = ActuatorSample(t=0.75, values={'propeller': 153.0}, non_finite=('rudder',))
    assert hold(fins_out) is None  # the rudder held is 0.55 s old
    assert (hold.non_finite, hold.non_finite_names) == (3, ('rudder',))
    assert (hold.completed, hold.incomplete, hold.lacking) == (1, 1, ('rudder',))
