"""Whole actuator samples from actuators published in messages of their own.

A vehicle's drivers often publish the fins and the thruster apart: two nodes on one
``actuators/joint_states`` topic, or one message per joint. The vehicle model and the surge
network need every actuator they read at once, so ``ActuatorHold`` holds the latest value of
each, with its stamp, and completes a partial sample from them. A sample that already holds
every actuator passes as it is (the held values are updated from it). An actuator the message
had but not finite (``ActuatorSample.non_finite``) is missing like one it did not have: a fin
encoder's dropout costs the samples until its value is older than the hold, not the
propeller's and the other fins' with them.
"""

import math

from model_aided_nav.core.types import ActuatorSample

HOLD_S = 1.0
"""s: how far from a sample's stamp a held value may be to complete it (twice a 2-Hz
driver's period)."""


class ActuatorHold:
    """Complete the partial actuator samples of ``names`` from the values held.

    A value is held only from a sample stamped at or after the one it replaces. ``completed``
    and ``incomplete`` count the partial samples; ``lacking`` names what the last incomplete
    one lacked. ``non_finite`` counts the samples with a non-finite actuator (any, needed or
    not), ``non_finite_names`` names the last one's.
    """

    def __init__(self, names, max_age_s=HOLD_S):
        self.names = tuple(names)
        self.max_age_s = max_age_s
        self.held = {}  # name -> (t, value)
        self.completed = 0
        self.incomplete = 0
        self.lacking = ()
        self.non_finite = 0
        self.non_finite_names = ()

    def __call__(self, sample):
        """Return ``sample`` whole, or None while one of ``names`` cannot complete it.

        Each missing actuator is given its latest value if that was stamped at most
        ``max_age_s`` from the sample; the sample keeps its own stamp.
        """
        values, t = sample.values, sample.t
        if sample.non_finite:
            self.non_finite += 1
            self.non_finite_names = sample.non_finite
        if math.isfinite(t):
            for name in self.names:
                if name in values and (name not in self.held or t >= self.held[name][0]):
                    self.held[name] = (t, values[name])
        missing = [name for name in self.names if name not in values]
        if not missing:
            return sample
        if math.isfinite(t) and all(name in self.held and abs(t - self.held[name][0])
                                    <= self.max_age_s for name in missing):
            self.completed += 1
            return ActuatorSample(t=t, values={**values, **{
                name: self.held[name][1] for name in missing}})
        self.incomplete += 1
        self.lacking = tuple(missing)
        return None


def actuator_parts(hold):
    """Return a hold's counters for diagnostics (none while every message came whole)."""
    out = {}
    if hold.completed or hold.incomplete:
        out = {'actuators/joint_states.parts_completed': hold.completed,
               'actuators/joint_states.parts_incomplete': hold.incomplete}
    if hold.lacking:
        out['actuators/joint_states.parts_lacking'] = (
            f'{", ".join(hold.lacking)} (none within {hold.max_age_s:g} s: '
            'interfaces.actuator_hold_s)')
    if hold.non_finite:
        out['actuators/joint_states.non_finite'] = hold.non_finite
        out['actuators/joint_states.non_finite_last'] = ', '.join(hold.non_finite_names)
    return out
