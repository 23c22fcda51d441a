"""Whether an aiding sensor agrees with the filter: its rejections and its windowed NIS.

A consistent filter's normalized innovation squared, ``ν = yᵀ S⁻¹ y``, is χ² with the
measurement's dimension as degrees of freedom, so over a sensor's last ``W`` samples
``Σ ν ~ χ²(Σ dof)``: its mean per degree of freedom lies in the two-sided band of
probability ``p`` unless the filter (or the sensor) is wrong (Bar-Shalom, Li & Kirubarajan
2001, §5.4). One sample outside the gate is a wild point; ``reacquire_after`` in a row, or a
window whose mean stays above the band, is a filter that has lost the sensor. Production INS
then re-initialize what the sensor observes rather than ignore it for good; ``Fusion`` does,
and ``SensorConsistency`` says when, and keeps the level (OK, WARN after a re-initialization,
ERROR when the one before it did not hold) until the sensor has been consistent again for a
whole window.
"""

from collections import deque

import numpy as np

from model_aided_nav.core import chi_square
from model_aided_nav.core.types import ERROR, OK, WARN

_BANDS = {}


def band(dof, probability):
    """Two-sided band ``(lo, hi)`` of the mean per dof of a χ²(``dof``) sum, at ``probability``."""
    key = (dof, probability)
    if key not in _BANDS:
        tail = 0.5 * (1.0 - probability)
        _BANDS[key] = (chi_square.quantile(tail, dof) / dof,
                       chi_square.quantile(1.0 - tail, dof) / dof)
    return _BANDS[key]


class NisWindow:
    """A sensor's last ``size`` accepted innovations: their NIS, and their mean.

    Two tests of a consistent filter (Bar-Shalom et al. 2001, §5.4): the NIS sum is
    χ²(Σ dof) (``high``: the filter is too sure of itself), and the innovations have zero
    mean: with each one whitened by its own ``S`` (``L⁻¹ y``, ``S = L Lᵀ``), their sum over
    ``n`` samples divided by ``√n`` is N(0, I), so its squared norm is χ²(dof) (``biased``:
    the filter is off by a steady amount that each sample alone hides in its noise — a start
    half a second off, a lever arm wrong by a metre).
    """

    def __init__(self, size, probability):
        self.size, self.probability = size, probability
        self.values = deque(maxlen=size)
        self.dof = deque(maxlen=size)
        self.whitened = deque(maxlen=size)

    def push(self, nis, y, S):
        """Add one sample's NIS and innovation ``y`` with its covariance ``S``."""
        self.values.append(nis)
        self.dof.append(len(y))
        self.whitened.append(np.linalg.solve(np.linalg.cholesky(S), y))

    def clear(self):
        """Forget the window (after a re-initialization the old innovations say nothing)."""
        self.values.clear()
        self.dof.clear()
        self.whitened.clear()

    @property
    def full(self):
        """Tell whether the window holds ``size`` samples."""
        return len(self.values) == self.size

    def mean(self):
        """Mean NIS per degree of freedom (NaN when empty)."""
        dof = sum(self.dof)
        return sum(self.values) / dof if dof else float('nan')

    def band(self):
        """Return the band of ``mean`` for the window's degrees of freedom."""
        return band(sum(self.dof), self.probability) if self.dof else (0.0, float('inf'))

    def high(self):
        """Tell whether the window is full and its mean NIS above the band."""
        return self.full and self.mean() > self.band()[1]

    def bias(self):
        """Squared norm of the whitened innovations' sum over √n, per dof (NaN if empty)."""
        if not self.whitened:
            return float('nan')
        total = np.sum(self.whitened, axis=0) / np.sqrt(len(self.whitened))
        return float(total @ total) / len(total)

    def biased(self):
        """Tell whether the window is full and its innovations' mean far from zero."""
        dof = self.dof[-1] if self.dof else 0
        return self.full and self.bias() > band(dof, self.probability)[1]


MAX_INFLATION = 100.0
"""The most a re-initialization scales the covariance by (10× in σ)."""
AGREEMENT = 0.25
"""Rejected innovations agree when a line through them leaves at most this share of them."""


def agree(samples, threshold):
    """Tell whether rejected innovations agree: the filter is off, not the sensor erratic.

    ``samples`` are ``(t, y, S)``. A filter that is off (a bad start, a transient it took,
    drift) sees innovations that change smoothly; a sensor throwing wild points scatters
    them. A straight line in time through them must leave residuals inside the gate
    (``threshold`` of each one's ``S``) or small beside the innovations themselves.
    """
    t = np.array([s[0] for s in samples])
    Y = np.array([s[1] for s in samples])
    A = np.column_stack([np.ones_like(t), t - t.mean()])
    residual = Y - A @ np.linalg.lstsq(A, Y, rcond=None)[0]
    inside = all(float(r @ np.linalg.solve(S, r)) <= threshold
                 for r, (_, _, S) in zip(residual, samples, strict=True))
    return inside or float(np.sqrt(np.mean(residual ** 2))) <= \
        AGREEMENT * float(np.sqrt(np.mean(Y ** 2)))


class SensorConsistency:
    """What one aiding sensor's innovations say, and what to do about them.

    ``judge(t, y, S, nis, threshold)`` is called once per sample the filter tried and returns
    ``(action, inflation)``: ``'apply'``, ``'reject'`` (outside the gate ``threshold``),
    ``'reset'`` (the filter has lost the sensor: scale the covariance by ``inflation``,
    re-initialize what the sensor observes, then apply) or ``'restart'`` (a reset that did
    not hold: the navigation states' covariance also goes back to its initial size).

    The filter has lost a sensor when ``reacquire_after`` samples in a row were rejected
    and they agree with each other (``agree``): the innovations say the filter is off by
    about their size, so the covariance is scaled by their mean NIS per degree of freedom
    (up to ``MAX_INFLATION``). Rejections that scatter are a faulty sensor and stay
    rejected, for up to three times as many; beyond that the sensor is taken back anyway
    (the covariance not scaled), since a working sensor must never be ignored for good. A
    full window of accepted samples whose NIS is above its band, or (``bias_test``) whose
    innovations are biased (``NisWindow``), is a filter that is too sure of itself: reset
    too, scaled by what the window shows. The bias test is for position fixes: a steady
    offset there is the filter's position being off, which nothing else corrects, while
    velocity and depth sensors carry small steady errors of their own (a DVL's bias, a
    pressure offset) that a window shows on a healthy vehicle, where a reset would only
    throw away what the filter had learnt. A sensor that is not ``primary`` (the compass, the model
    velocities: they observe states that only the filter's other sensors separate) is
    re-acquired instead (``'reacquire'``: applied with its noise inflated to the gate), after
    the rejections only. ``status()`` is the sensor's consistency for diagnostics; each
    change of it goes to ``log(level, text)``.
    """

    def __init__(self, reacquire_after, window, probability, primary=True, log=None,
                 bias_test=False):
        self.primary, self.log, self.bias_test = primary, log, bias_test
        self.reacquire_after = reacquire_after
        self.window = NisWindow(window, probability)
        self.rejected = deque(maxlen=3 * reacquire_after)  # (t, y, S, nis) in a row
        self.good_in_a_row = 0
        self.applied_since_reset = None  # None: no reset yet
        self.resets = 0
        self.restarts = 0
        self.level, self.message = OK, 'ok'

    def judge(self, t, y, S, nis, threshold):
        """Return ``(action, inflation)`` for one sample (see the class docstring).

        ``nis`` is ``yᵀ S⁻¹ y``. The window holds the samples inside the gate: one wild point
        must not count as a window of them, and a run of rejections is counted as such.
        """
        dof = len(y)
        gated = nis > threshold
        if not gated:
            self.window.push(nis, y, S)
        inconsistent = self.inconsistent()
        if gated:
            self.rejected.append((t, y, S, nis))
            self.good_in_a_row = 0
            n = len(self.rejected)
            last = list(self.rejected)[-self.reacquire_after:]
            if n < self.reacquire_after:
                return 'reject', 1.0
            agreeing = not self.primary or agree([s[:3] for s in last], threshold)
            if not agreeing and n < self.rejected.maxlen:
                if n == self.reacquire_after:
                    self._set(max(self.level, WARN), f'{n} rejected in a row that disagree '
                                                     'with each other: a faulty sensor')
                return 'reject', 1.0
            why = f'{n} rejected in a row'
            # Taken back after scattering, it says nothing of the covariance: not scaled.
            inflation = sum(s[3] for s in last) / (dof * len(last)) if agreeing else 1.0
        elif self.primary and inconsistent:
            why = inconsistent
            inflation = max(self.window.mean(), self.window.bias())
        else:
            self.rejected.clear()
            self.good_in_a_row = 0 if inconsistent else self.good_in_a_row + 1
            if self.applied_since_reset is not None:
                self.applied_since_reset += 1
            if self.level != OK and self.good_in_a_row >= self.window.size:
                self._set(OK, f'consistent again for {self.good_in_a_row} samples')
            return 'apply', 1.0
        self.rejected.clear()
        self.good_in_a_row = 0
        if not self.primary:
            self._set(max(self.level, WARN), f'{why}: re-acquired with its noise inflated')
            return 'reacquire', 1.0
        # The sensor is lost: re-initialize what it observes. If the last reset was not
        # followed by a single consistent sample, it did not hold: restart the navigation.
        restart = self.applied_since_reset == 0
        self.applied_since_reset = 0
        self.window.clear()
        inflation = min(max(inflation, 1.0), MAX_INFLATION)
        if restart:
            self.restarts += 1
            self._set(ERROR, f'{why} again after a re-initialization: navigation restarted')
            return 'restart', inflation
        self.resets += 1
        self._set(max(self.level, WARN), f'{why}: re-initialized from it')
        return 'reset', inflation

    def inconsistent(self):
        """Return what the window of accepted innovations says is wrong ('' when nothing)."""
        if self.window.high():
            return 'windowed NIS above its band'
        if self.bias_test and self.window.biased():
            return 'innovations biased over a window'
        return ''

    def status(self):
        """``(level, message)``: the last re-initialization's, or what the window says."""
        inconsistent = self.inconsistent()
        if self.level == OK and inconsistent:
            return WARN, inconsistent
        return self.level, self.message

    def _set(self, level, message):
        self.level, self.message = level, message
        if self.log is not None:
            self.log(level, message)
