"""Counters of one input of the fusion core, for diagnostics, and its episodes of trouble."""

from dataclasses import dataclass, field
from typing import Callable, Optional

from model_aided_nav.core.types import ERROR, OK, WARN

ALL_REJECTED = 5  # a sensor with this many messages, every one rejected, is an ERROR
EPISODE_S = 10.0  # unusable messages (NaN, unreadable) or an IMU gap: WARN this long after


@dataclass
class SensorStats:
    """Counters of one input, for diagnostics.

    ``reason`` is why the last rejected message was rejected; ``covariance_invalid`` counts
    the messages whose covariance was malformed (``covariance_error`` the last reason), which
    were taken with the configured noise.
    """

    received: int = 0
    applied: int = 0
    rejected_invalid: int = 0
    rejected_gate: int = 0
    rejected_stale: int = 0
    rejected_ahead: int = 0  # stamped ahead of the IMU by more than max_ahead_s
    consecutive_rejections: int = 0  # outside the gate, since the last one applied
    unusable_in_a_row: int = 0  # rejected otherwise (invalid, stale, ahead), the same
    last_stamp: Optional[float] = None
    last_nis: float = float('nan')
    reason: str = ''
    covariance_invalid: int = 0
    covariance_error: str = ''
    notes: dict = field(default_factory=dict)
    log: Optional[Callable] = None  # (level, text): the filter's event log
    clock: Optional[Callable] = None  # the filter's time (s; None before it starts)
    trouble_t: Optional[float] = None  # the latest trouble (``trouble``), filter time
    trouble: str = ''
    troubles: int = 0  # in the episode under way

    @property
    def rejected(self):
        """Every rejection, whatever its kind."""
        return self.rejected_invalid + self.rejected_gate + self.rejected_stale + \
            self.rejected_ahead

    def counts(self):
        """Return the counters as a plain dict (for summaries), without the callbacks."""
        return {k: v for k, v in vars(self).items() if k not in ('log', 'clock')}

    def note_trouble(self, what, t=None):
        """Note an unusable message or an IMU gap at filter time ``t`` (default: now).

        The sensor is WARN until ``EPISODE_S`` after the latest; the first of an episode (none
        in the ``EPISODE_S`` before it) is logged, the others only counted. Before the filter
        has a time, a rejection is only counted.
        """
        t = self.clock() if t is None and self.clock is not None else t
        if t is None:
            return
        if self.trouble_t is None or t - self.trouble_t > EPISODE_S:
            self.troubles = 0
            if self.log is not None:
                self.log(WARN, what)
        self.troubles += 1
        self.trouble, self.trouble_t = what, t

    def troubled(self, now):
        """Say whether the latest trouble is less than ``EPISODE_S`` before ``now``."""
        return self.trouble_t is not None and now is not None and \
            now - self.trouble_t <= EPISODE_S

    def reject(self, kind, reason):
        """Count one rejection of ``kind`` (``invalid``, ``gate``, ``stale``, ``ahead``)."""
        setattr(self, f'rejected_{kind}', getattr(self, f'rejected_{kind}') + 1)
        if kind == 'invalid':
            self.note_trouble(f'unusable message: {reason}')
        if kind == 'gate':
            self.consecutive_rejections += 1
        else:
            self.unusable_in_a_row += 1
            if self.unusable_in_a_row == ALL_REJECTED and self.log is not None:
                self.log(ERROR, f'{ALL_REJECTED} rejected in a row: {reason}')
        self.reason = reason

    def accept(self):
        """Count one message applied."""
        if self.unusable_in_a_row >= ALL_REJECTED and self.log is not None:
            self.log(OK, f'applied again after {self.unusable_in_a_row} rejected')
        self.applied += 1
        self.consecutive_rejections = self.unusable_in_a_row = 0
