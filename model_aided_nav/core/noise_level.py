"""Trajectory-based noise-level switching (paper Algorithm 1).

The vehicle model is less accurate in tight turns than in steady flight, and a turn is known
from the actuators before it shows in the innovations: while the rudder deflection exceeds a
threshold, and for a settle time after, the model-output error Δv_wb^b uses inflated Markov
parameters (T, γ through its steady σ) and inflated white measurement noise ξ. Which values
are inflated is configuration (``ModelAiding``), not code.

``NoiseLevel.inflated(t)`` answers for any time at or after the last rudder sample; the fusion
core stores the answer with each IMU step so that a re-propagation uses the level that was in
force then.
"""

import math


class NoiseLevel:
    """Algorithm 1's state: the last time the rudder was beyond the threshold."""

    def __init__(self, threshold_rad, settle_s):
        self.threshold_rad = threshold_rad
        self.settle_s = settle_s
        self.last_above = None  # stamp of the latest sample beyond the threshold
        self.above = False      # whether the latest sample was beyond it
        self.t_last = -math.inf

    def rudder(self, t, angle_rad):
        """Take a rudder deflection (rad) stamped ``t``; older or non-finite ones are ignored.

        Returns False for an ignored sample.
        """
        if not (math.isfinite(t) and math.isfinite(angle_rad)) or t < self.t_last:
            return False
        self.t_last = t
        self.above = abs(angle_rad) > self.threshold_rad
        if self.above:
            self.last_above = t
        return True

    def inflated(self, t):
        """Say whether the rudder is beyond the threshold or settled for less than settle_s."""
        if self.last_above is None:
            return False
        return self.above or t - self.last_above < self.settle_s
