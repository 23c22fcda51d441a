"""Output predictor (ins_node): the fused state carried to "now" at IMU rate.

The fusion filter publishes its state at a few Hz and applies measurements late; the vehicle's
controllers want a solution at every IMU sample with the least delay. The predictor keeps the
last ``buffer_s`` of raw IMU samples; on each fused state (time ``t_f``, ``NavState``, biases)
it restarts from it and re-integrates the buffered samples after ``t_f`` with the same
``strapdown.step`` and bias correction as the filter, so at the filter's own stamps the two
agree to rounding. Between fused states (or when they stop coming) it is a free-inertial INS
and says so through ``free_inertial_s``.

A gap (longer than ``jump_s``) is crossed as the filter bridges it, in steps of the IMU's
nominal period (``rate_hz``) holding the last sample (``strapdown.held_samples``). A gap
longer than ``max_gap_s`` is not crossed: the state is dropped until the next fused one, as
the filter drops its own beyond ``imu.max_bridge_s``.

Position is carried as the fused map position plus the INS displacement since the fused state
(local NED about the fused point), so the predictor needs no map datum of its own.
"""

from collections import deque
import math

import numpy as np

from model_aided_nav.core import earth, strapdown
from model_aided_nav.core.stamps import ForwardJumps


class OutputPredictor:
    """IMU-rate navigation from the latest fused state.

    Feed ``imu(t, values)`` with raw samples (ω_ib^b rad/s then f_ib^b m/s², FRD) and
    ``reset(t, nav, b_g, b_a, p_map_n)`` with fused states; read ``nav``, ``p_map_n()``.
    """

    def __init__(self, buffer_s=2.0, jump_s=0.5, max_gap_s=120.0, rate_hz=100.0,
                 earth_rate=True):
        self.buffer_s, self.max_gap_s, self.rate_hz = buffer_s, max_gap_s, rate_hz
        self.earth_rate = earth_rate  # False: rates w.r.t. n (an AHRS), as Fusion takes them
        self._jumps = ForwardJumps(jump_s)
        self.samples = deque()
        self.nav = None
        self.t = None
        self.t_fused = None
        self.b = [0.0] * 6
        self.anchor = None  # (earth.NedFrame at the fused point, its map position p_n)
        self.rejected = 0
        self.superseded = 0  # samples older than a fused state that arrived before them
        self.dropped = 0  # states dropped at a gap longer than max_gap_s
        self._last = None  # (previous raw, last raw) samples integrated up to ``t``

    @property
    def ready(self):
        """True once a fused state has arrived."""
        return self.nav is not None

    def free_inertial_s(self):
        """Seconds integrated since the last fused state (None before the first)."""
        return None if self.t_fused is None else self.t - self.t_fused

    def imu(self, t, values):
        """Add one raw IMU sample; advance the state if there is one.

        False if it was rejected, or held back as a forward jump (``core.stamps``: passed on
        with the next sample if that confirms a gap, dropped as a wild stamp if not).
        """
        values = tuple(map(float, values))
        if not (math.isfinite(t) and all(map(math.isfinite, values))):
            self.rejected += 1
            return False
        passed, wild = self._jumps.push(t, values)
        self.rejected += wild
        taken = [self._take(*sample) for sample in passed]
        return bool(taken) and taken[-1]

    def _take(self, t, values):
        if self.samples and t <= self.samples[-1][0]:
            self.rejected += 1
            return False
        if self.nav is not None and t - self.t > self.max_gap_s:
            self.dropped += 1
            self.nav = self.t = self.t_fused = None
            self.samples.clear()
        self.samples.append((t, values))
        while self.samples[-1][0] - self.samples[0][0] > self.buffer_s:
            self.samples.popleft()
        if self.nav is not None:
            if t > self.t:
                self._integrate(t, values)
            elif t < self.t:
                self.superseded += 1
        return True

    def reset(self, t, nav, b_g, b_a, p_map_n):
        """Restart from a fused state at ``t`` and re-integrate the buffered samples after it."""
        self.b = np.r_[b_g, b_a].tolist()  # floats: the strapdown is scalar arithmetic
        self.nav, self.t, self.t_fused = nav, t, t
        self.anchor = (earth.NedFrame(earth.Datum(nav.lat, nav.lon, nav.h)),
                       np.asarray(p_map_n, dtype=float).tolist())
        before = [s for s in self.samples if s[0] <= t]
        self._last = (before[-2][1] if len(before) > 1 else None,
                      before[-1][1] if before else None)
        for ts, values in [s for s in self.samples if s[0] > t]:
            self._integrate(ts, values)

    def _inertial(self, values):
        if self.earth_rate or values is None:
            return values
        return strapdown.inertial_rate(self.nav, values)

    def _corrected(self, values):
        return None if values is None else strapdown.less_biases(values, self.b)

    def _integrate(self, t, values):
        previous, last = self._last
        if last is None:  # nothing before the fused stamp: hold this sample over the interval
            last = values
        a, b = self._corrected(self._inertial(last)), self._corrected(self._inertial(values))
        previous = self._corrected(self._inertial(previous))
        dt = t - self.t
        n = 1 if dt <= self._jumps.jump_s else math.ceil(dt * self.rate_hz)
        for held in strapdown.held_samples(previous, a, b, n):
            self.nav = strapdown.step(self.nav, *strapdown.interval(
                *held, held=not self.earth_rate), dt / n)
        self.t = t
        self._last = (last, values)

    # The two outputs below run at every IMU sample: float arithmetic, no numpy.

    def p_map_n(self):
        """Map position (NED m, a tuple): the fused one plus the displacement since."""
        ned, p_fused = self.anchor
        moved = ned.point(self.nav.lat, self.nav.lon, self.nav.h)
        return tuple(p + d for p, d in zip(p_fused, moved, strict=True))

    def omega_eb_b(self):
        """Body rate relative to the earth at the last sample (rad/s, FRD; a tuple)."""
        nav = self.nav
        w_ie, w_en, _, _ = strapdown.frame_rates(nav.lat, nav.h, nav.vn, nav.ve)
        w_in = [a + b for a, b in zip(w_ie, w_en, strict=True)]
        R = strapdown.rotation(nav.qx, nav.qy, nav.qz, nav.qw)
        return tuple(w - (R[0][i] * w_in[0] + R[1][i] * w_in[1] + R[2][i] * w_in[2])
                     for i, w in enumerate(self._corrected(self._inertial(self._last[1]))[:3]))
