"""The aiding switch: which velocity the filter is given, DVL or a model, or both.

Modes:

- ``dvl``: the DVL only, every sample (the traditional aided INS: the filter's own gate and
  its NaN handling judge them, as without a switch); ``model`` / ``dl``: the model source only
  (``dl`` is the surge network's); ``none``: neither (position and depth aiding only).
- ``auto``: the paper's switch. The DVL while it is trusted, else the model source.
- ``both``: the DVL while it is trusted *and* the model source all the time, so the filter's
  current and model-error states are calibrated against the DVL before it fails.

The DVL is trusted after ``recover_samples`` good samples in a row and distrusted at the
first bad one or when no good sample has come for ``timeout_s`` (freshness). A sample is bad
when its velocity is not finite (a DVL's "no bottom lock"), faster than ``max_speed_m_s``,
stamped more than ``timeout_s`` after it arrived (``now``: a DVL clock ahead of the
vehicle's, whose samples the filter cannot place, ``dvl_ahead``), or more than ``timeout_s``
before the latest model sample (a DVL clock behind the vehicle's, or a DVL that late: not
fresh where the model is, ``dvl_behind``). Judged on stamps alone, a DVL ahead was trusted
and the model dropped; one behind was trusted at its own stamps and not at the model's, and
the source flipped at every sample. A trusted DVL that timed out starts over: after a
failure, the hysteresis asks for a run of good samples again, so a flickering DVL does not
flip the source every second.

The switch only routes measurements; the filter state is continuous through a switch
because nothing is reset (the test checks that the fused position does not jump).
Decisions are made on stamps, not on arrival: a model sample is forwarded in ``auto`` when
the DVL is not trusted at its stamp, judged from the DVL samples seen so far.
"""

from dataclasses import dataclass
import math
from typing import Literal

from model_aided_nav.core.config import param

MODES = ('dvl', 'model', 'dl', 'auto', 'both', 'none')
MODEL_SOURCES = ('kinetic', 'dl')


@dataclass(frozen=True, kw_only=True)
class SwitchConfig:
    """Parameters of the aiding switch."""

    mode: Literal['dvl', 'model', 'dl', 'auto', 'both', 'none'] = param(
        'auto', live=True, doc='which velocity aiding the filter gets')
    model_source: Literal['kinetic', 'dl'] = param(
        'kinetic', doc='model source in auto and both: the vehicle model or the surge network')
    timeout_s: float = param(3.0, unit='s', lo=0.01, live=True,
                             doc='no good DVL sample for this long: DVL not trusted')
    max_speed_m_s: float = param(5.0, unit='m/s', lo=0.1, live=True,
                                 doc='faster DVL samples are bad')
    recover_samples: int = param(5, lo=1, live=True,
                                 doc='good DVL samples in a row to trust it again')

    def uses_dvl(self):
        """Say whether DVL samples can reach the filter in this mode."""
        return self.mode in ('dvl', 'auto', 'both')

    def model_topic_source(self):
        """Return the model source whose samples can reach the filter (None if none can)."""
        if self.mode in ('model', 'dl'):
            return {'model': 'kinetic', 'dl': 'dl'}[self.mode]
        return self.model_source if self.mode in ('auto', 'both') else None


class AidingSwitch:
    """Routes DVL and model samples by mode and DVL validity; records the source it chose.

    ``dvl(t, v)`` and ``model(t)`` return True when the sample goes to the filter. ``source``
    is what the filter is currently given (``dvl``, ``kinetic``, ``dl``, ``dvl+kinetic``,
    ``dvl+dl`` or ``none``); ``changes`` lists (t, source) each time it changed.
    """

    def __init__(self, config=SwitchConfig()):
        self.config = config
        self.trusted = False
        self.good_run = 0
        self.last_good_t = None
        self.last_t = None  # latest DVL stamp seen
        self.model_t = None  # latest model stamp seen (not ahead of its arrival)
        self.counts = {'dvl_good': 0, 'dvl_bad': 0, 'dvl_forwarded': 0,
                       'model_forwarded': 0, 'model_dropped': 0, 'dvl_lost': 0,
                       'dvl_ahead': 0, 'dvl_behind': 0}
        self.source = None
        self.changes = []

    def dvl_trusted(self, t):
        """Say whether the DVL is trusted at stamp ``t`` (from the samples seen so far)."""
        return self.trusted and self.last_good_t is not None and \
            t - self.last_good_t <= self.config.timeout_s

    def dvl(self, t, v=None, now=None):
        """Take a DVL sample at ``t``, velocity ``v`` (3, NaN without bottom lock); True: forward.

        ``now`` is when it arrived (s, the vehicle's clock; None: unknown). In ``dvl`` mode
        every sample goes, unread (``v`` may be None).
        """
        c = self.config
        if c.mode == 'dvl':
            self.counts['dvl_forwarded'] += 1
            self._choose(t)
            return True
        if self.last_t is not None and t <= self.last_t:
            return False  # a duplicate or out of order: the DVL's state is judged in order
        if self.trusted and not self.dvl_trusted(t):
            self._lose(t)
        self.last_t = t
        ahead = now is not None and t > now + c.timeout_s
        behind = self.model_t is not None and t < self.model_t - c.timeout_s
        if ahead or behind:
            self.counts['dvl_ahead' if ahead else 'dvl_behind'] += 1
        good = not (ahead or behind) and all(math.isfinite(x) for x in v) and \
            math.sqrt(sum(x * x for x in v)) <= c.max_speed_m_s
        if good:
            self.counts['dvl_good'] += 1
            self.good_run += 1
            self.last_good_t = t
            if not self.trusted and self.good_run >= c.recover_samples:
                self.trusted = True
        else:
            self.counts['dvl_bad'] += 1
            if self.trusted:
                self._lose(t)
            self.good_run = 0
        forward = good and self.trusted and c.uses_dvl()
        if forward:
            self.counts['dvl_forwarded'] += 1
        self._choose(t)
        return forward

    def _lose(self, t):
        self.trusted = False
        self.good_run = 0
        self.counts['dvl_lost'] += 1

    def model(self, t, now=None):
        """Take a model-source sample at ``t`` (arrived at ``now``); True: to the filter."""
        c = self.config
        if (now is None or t <= now + c.timeout_s) and (self.model_t is None
                                                         or t > self.model_t):
            self.model_t = t
        if c.mode in ('model', 'dl', 'both'):
            forward = True
        elif c.mode == 'auto':
            forward = not self.dvl_trusted(t)
        else:
            forward = False
        self.counts['model_forwarded' if forward else 'model_dropped'] += 1
        self._choose(t)
        return forward

    def current_source(self, t):
        """Return what the filter is given at ``t``."""
        c = self.config
        model = c.model_topic_source()
        dvl = c.uses_dvl() and self.dvl_trusted(t)
        if c.mode == 'auto':
            return 'dvl' if dvl else model
        if c.mode == 'both':
            return f'dvl+{model}' if dvl else model
        return 'dvl' if c.mode == 'dvl' else model or 'none'

    def _choose(self, t):
        source = self.current_source(t)
        if source != self.source:
            self.source = source
            self.changes.append((t, source))
