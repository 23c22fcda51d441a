"""Trajectory-based noise-level switching (paper Algorithm 1, widened to every manoeuvre).

The vehicle model is less accurate in manoeuvres than in steady flight, and a manoeuvre is
known from the actuators and the attitude before it shows in the innovations. The paper's
Algorithm 1 looks at the rudder; the same 3-DOF model also errs after a shaft-speed step (the
surge transient, 18 mm/s RMS against 1.8 in steady flight on REMUS's ``speed_steps``) and in
pitched flight (depth changes, where heave and pitch dynamics it leaves out dominate). So the
vehicle is manoeuvring while the rudder deflection or the pitch exceeds its threshold, at a
step of the effective shaft speed beyond a fraction of the speed held before, and for a settle
time after any of them; the model-output error Δv_wb^b then uses inflated Markov parameters
(T, γ through its steady σ) and inflated white measurement noise ξ. Which values are inflated
is configuration (``ModelAiding``), not code; ``identify`` measures the model's error in and
out of these manoeuvres with this same class (``manoeuvring``).

``NoiseLevel.inflated(t)`` answers for any time at or after the last input; the fusion core
stores the answer with each IMU step so that a re-propagation uses the level that was in force
then.
"""

import math

import numpy as np

MIN_SHAFT_RAD_S = 10.0
"""rad/s: the least shaft speed a step is measured against (about 100 rpm), so that a start
from rest is one step and not a step per sample."""


class NoiseLevel:
    """Algorithm 1's state: whether, and when last, the vehicle was manoeuvring.

    ``shaft_step``: the fraction of the held effective shaft speed a change must exceed to be
    a step (None: shaft steps are not looked at); ``pitch_threshold_rad`` likewise (None: off).
    """

    def __init__(self, threshold_rad, settle_s, shaft_step=None, pitch_threshold_rad=None):
        self.threshold_rad = threshold_rad
        self.settle_s = settle_s
        self.shaft_step = shaft_step
        self.pitch_threshold_rad = pitch_threshold_rad
        self.last_above = None  # stamp of the latest sample of a manoeuvre
        self.above = {'rudder': False, 'pitch': False}  # the latest sample beyond its threshold
        self.t_last = {'rudder': -math.inf, 'pitch': -math.inf, 'shaft': -math.inf}
        self.shaft_held = None  # the effective shaft speed since the last step

    def _take(self, kind, t, value):
        if not (math.isfinite(t) and math.isfinite(value)) or t < self.t_last[kind]:
            return False
        self.t_last[kind] = t
        return True

    def _mark(self, t):
        self.last_above = t if self.last_above is None else max(self.last_above, t)

    def _beyond(self, kind, t, value, threshold):
        if not self._take(kind, t, value):
            return False
        self.above[kind] = abs(value) > threshold
        if self.above[kind]:
            self._mark(t)
        return True

    def rudder(self, t, angle_rad):
        """Take a rudder deflection (rad) stamped ``t``; older or non-finite ones are ignored.

        Returns False for an ignored sample.
        """
        return self._beyond('rudder', t, angle_rad, self.threshold_rad)

    def pitch(self, t, angle_rad):
        """Take the vehicle's pitch (rad) at ``t``, as ``rudder`` (ignored when off)."""
        if self.pitch_threshold_rad is None:
            return True
        return self._beyond('pitch', t, angle_rad, self.pitch_threshold_rad)

    def shaft(self, t, speed_rad_s):
        """Take the effective shaft speed (rad/s, ``vehicle.effective_shaft``), as ``rudder``."""
        if self.shaft_step is None:
            return True
        if not self._take('shaft', t, speed_rad_s):
            return False
        held = self.shaft_held
        if held is None:
            self.shaft_held = speed_rad_s
        elif abs(speed_rad_s - held) > self.shaft_step * max(abs(held), MIN_SHAFT_RAD_S):
            self.shaft_held = speed_rad_s
            self._mark(t)
        return True

    def inflated(self, t):
        """Say whether the vehicle manoeuvres at ``t`` or did less than settle_s before."""
        if self.last_above is None:
            return False
        return any(self.above.values()) or t - self.last_above < self.settle_s


def manoeuvring(level, t, rudder, shaft=None, pitch=None):
    """Mark the samples ``level`` (a fresh ``NoiseLevel``) calls a manoeuvre, on arrays.

    ``t`` stamps (s); ``rudder`` effective rudder (rad); ``shaft`` effective shaft speed
    (rad/s) and ``pitch`` (rad) where known. Returns a bool array, as the fusion would see it.
    """
    out = np.zeros(len(t), dtype=bool)
    for k, stamp in enumerate(np.asarray(t, dtype=float).tolist()):
        level.rudder(stamp, float(rudder[k]))
        if shaft is not None:
            level.shaft(stamp, float(shaft[k]))
        if pitch is not None:
            level.pitch(stamp, float(pitch[k]))
        out[k] = level.inflated(stamp)
    return out
