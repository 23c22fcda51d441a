"""Stamps that jump: forward, held until the next sample; back, confirmed by what follows.

A stream that rejects whatever is stamped at or before its last sample (the IMU in the filter
and in the output predictor) is at the mercy of one wild stamp: a single IMU message stamped
30 s ahead (a clock glitch, a corrupted header) made the filter dead-reckon 30 s forward at
once and then reject every real sample as stale until the clock caught up; a stamp a day
ahead would have frozen the node for minutes bridging it, then navigation for the day.

A jump and a real gap look alike until the next sample. ``ForwardJumps`` holds back a sample
stamped more than ``jump_s`` after the last one passed on, and decides on the next:

- stamped after it, by no more than the jump itself: the stream carries on from there, a
  real gap (an outage, a restart): both are passed on, the gap one sample late;
- stamped at or before it: the stream carries on from before, the held sample was wild: it
  is dropped and counted, and the new one is judged as if it had not been there;
- further ahead still: the held one is dropped and counted, the new one is judged alone.

One wild sample is caught this way; a burst of wild stamps that run on from each other is
indistinguishable from a clock step and passes as one.

Stamps that go back or repeat pass through: the stream's own stale check deals with them.
When the clock they come from was set back (a bag replayed again without ``/clock``, a vehicle
clock stepped back) that check takes nothing until the stamps pass the old ones;
``BackSteps`` tells a step from a glitch (``faults``: a second stamped 30 s back, then the
stream as before) by ``confirm_s`` of samples behind, in order among themselves.
"""

import math


class ForwardJumps:
    """Pass on ``(t, item)`` pairs; hold a forward jump of more than ``jump_s`` until confirmed."""

    def __init__(self, jump_s):
        if not jump_s > 0.0:
            raise ValueError(f'jump_s must be > 0, got {jump_s!r}')
        self.jump_s = float(jump_s)
        self.last = -math.inf  # stamp of the latest sample passed on
        self.held = None
        self.wild = 0  # samples dropped as wild stamps

    def push(self, t, item):
        """Take a sample stamped ``t`` (s).

        Returns ``(passed, wild)``: the ``(t, item)`` pairs to pass on now, and whether this
        sample showed the held one to be a wild stamp (dropped, counted in ``wild``).
        """
        out, wild = [], False
        if self.held is not None:
            t_held = self.held[0]
            if t_held < t and t - t_held <= t_held - self.last:
                out.append(self.held)
                self.last = t_held
            else:
                wild = True
                self.wild += 1
            self.held = None
        if self.last > -math.inf and t - self.last > self.jump_s and not out:
            self.held = (t, item)
            return out, wild
        out.append((t, item))
        self.last = max(self.last, t)
        return out, wild


class BackSteps:
    """Confirm that a stream's clock stepped back: ``push(t)`` is True once it did.

    Confirmed when the samples stamped more than ``step_s`` before the newest one so far have
    run on, each after the one before and within ``step_s`` of it, for ``confirm_s``; a
    sample back at the stream as it was ends the run. After a confirmed step the stream
    starts anew from it. The stamps are taken through ``ForwardJumps(step_s)``: one wild
    stamp an hour ahead made the whole stream after it look an hour behind.
    """

    def __init__(self, step_s, confirm_s):
        self.step_s, self.confirm_s = float(step_s), float(confirm_s)
        self.last_step_s = None  # how far back the last confirmed step went
        self.reset()

    def reset(self):
        """Forget the stream (its owner started afresh)."""
        self.newest = -math.inf
        self.forward = ForwardJumps(self.step_s)
        self.run = None  # (first, last) stamp of the samples behind

    def push(self, t):
        """Take a stamp (s); True when it confirms a step back."""
        if not math.isfinite(t):
            return False
        stepped = False
        for passed, _ in self.forward.push(t, None)[0]:
            stepped = self._take(passed) or stepped
        return stepped

    def _take(self, t):
        if t >= self.newest - self.step_s:
            self.newest = max(self.newest, t)
            self.run = None
            return False
        if self.run is None or not self.run[1] < t <= self.run[1] + self.step_s:
            self.run = (t, t)
        else:
            self.run = (self.run[0], t)
        if self.run[1] - self.run[0] < self.confirm_s:
            return False
        self.last_step_s = self.newest - self.run[0]
        self.reset()
        self.newest = t
        return True
