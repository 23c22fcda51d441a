"""The fusion core: strapdown + ESKF + aiding, with a timeline for late and bad measurements.

One object owns the estimate. It is fed samples in core types in the order they arrive; it
never raises on bad data: it rejects, counts, and reports in ``health()``.

Timeline (``core.timeline``). Every IMU step stores its state in a bounded history; a
measurement is applied at the step of its stamp, a late one carried to the present by the
error-state transition or by re-running the history after it.

Robustness. Non-finite or structurally bad samples are rejected by the adapters or here and
counted. IMU samples that repeat or go back in time are rejected; a gap longer than
``imu_gap_s`` is bridged by sub-steps holding the last sample, and reported, once the next
sample confirms it: a lone sample stamped that far ahead is a wild stamp, dropped
(``core.stamps``). Beyond ``imu.max_bridge_s`` the INS has nothing left to carry (and
bridging a clock step of a day would take minutes): the state is dropped and the filter starts
again through the initializer, as at start-up. χ² gating per sensor, and a filter that
notices when it is wrong (``core.consistency``): rejections in a row that agree, or a window
of accepted innovations too large or biased, re-initialize what the DVL, depth or fixes
observe, with the navigation covariance scaled by what the innovations showed; a sensor
that is lost, or whose every message is rejected, is a WARN or ERROR with the reason and an
event with its time. A measurement is predicted at its own stamp from the IMU step at or
before it. A measurement stamped ahead of the IMU waits for it; one still more than
``max_ahead_s`` ahead once the IMU has taken another sample comes from a clock that is ahead
of the vehicle's (a DVL or topside clock set wrong), not from an IMU that stalled: it is
rejected and counted (``rejected_ahead``) rather than held, or applied an hour later.

The IMU's rate by its stamps is in ``health()``; one more than ``RATE_TOLERANCE`` off
``imu.rate_hz`` is a warning, as the history (``history_s`` × the rate, in samples) and the
gap bridge are sized by it: a 200-Hz IMU under the 100-Hz default kept 10 s of history.
"""

from collections import Counter, deque
from functools import partial
import math

import numpy as np

from model_aided_nav.core import aiding, chi_square, earth, eskf, frames, strapdown
from model_aided_nav.core.consistency import SensorConsistency
from model_aided_nav.core.sensor_stats import ALL_REJECTED, SensorStats
from model_aided_nav.core.sensors import AIDING, OBSERVES, SENSORS, Mount
from model_aided_nav.core.stamps import ForwardJumps
from model_aided_nav.core.timeline import Anchor, Step, Timeline, TimelineEntry
from model_aided_nav.core.types import ERROR, OK, WARN, HealthStatus, NavSolution

L = eskf.LAYOUT
_POSE = np.ix_(*[np.r_[L.p, L.att]] * 2)  # the outputs' [δp, φ] block of P
RATE_TOLERANCE = 0.1  # relative: the IMU's rate by its stamps against imu.rate_hz
EXTRAPOLATE_S = 1e-4  # a measurement stamped later than its IMU step: predicted at its stamp
NAVIGATION = slice(L.p.start, L.ba.stop)
"""The states a re-initialization scales, and a restart returns to their initial covariance."""
# A correction this large in velocity (m/s) or attitude (rad) moves the state far enough that
# the measurement's Jacobian, taken before it, is wrong (``Fusion._iterate``).
RELINEARIZE = (0.01, 1e-3)
ITERATIONS = 5  # Gauss-Newton steps of one update at most
CONVERGED = 1e-3  # a step below this share of every state's posterior σ ends them


def _turn(dt, noise):
    """Return the trend's step over ``dt``, its Markov decay and turn: a (2, 2) matrix (NE)."""
    a = noise.current_rate_turn * dt
    cos, sin = math.cos(a), math.sin(a)
    return math.exp(-dt / noise.current_rate_tau_s) * np.array([[cos, -sin], [sin, cos]])


class Fusion(Timeline):
    """The navigation filter.

    Feed it ``imu``, ``dvl``, ``depth``, ``fix``, ``heading`` and ``water_velocity`` samples;
    read ``solution()``, ``current()``, ``biases()``, ``health()``.
    """

    def __init__(self, config):
        super().__init__(max(2, int(config.history_s * config.imu.rate_hz)))
        self.config = config
        self.noise = config.process_noise()
        # Nominal and in-a-manoeuvre noise (Algorithm 1), keyed by "inflated"; the process models
        # also by "bridged" (an IMU gap), as ``Anchor.level``.
        self.noises = {False: self.noise, True: config.process_noise(inflated=True)}
        self.processes = {(inflated, bridged): eskf.ProcessModel(config.process_noise(
            inflated=inflated, bridged=bridged)) for inflated in (False, True)
            for bridged in (False, True)}
        self.noise_level = config.model.noise_level()
        # With the manoeuvre's error a state of its own, it appears with the manoeuvre: its
        # variance is added at the onset, uncorrelated with the rest (``_advance``).
        self._onset = None
        if config.model.transient:
            self._onset = np.zeros((L.size, L.size))
            self._onset[L.mt, L.mt] = np.diag(np.square(config.model.transient_sigma(True)))
        self.events = deque(maxlen=1000)  # (t, sensor, level, text), as they happen
        self.event_count = 0
        self.stats = {name: SensorStats(log=partial(self._log, name), clock=lambda: self.t)
                      for name in SENSORS}
        self.consistency = {}
        for name, sensor in AIDING.items():
            g = sensor.config(config).gate
            self.consistency[name] = SensorConsistency(
                g.reacquire_after, g.window, g.window_probability, name in OBSERVES,
                partial(self._log, name), bias_test=name == 'fix')
        self.nominal = None
        self.t = None
        # The covariance: an anchor, the time elapsed since (sum of IMU steps), the raw IMU
        # sample at the state's time (its specific force enters F), and the last P computed.
        self._anchor = None
        self._elapsed = 0.0
        self._imu_now = None
        self._P_cache = (None, None, None, None)
        self._previous_imu = None
        self._last_imu = None
        self._started = False
        self._jumps = ForwardJumps(config.imu.gap_s)
        self._periods = deque(maxlen=500)  # the IMU's latest sample intervals, not gaps
        self.seeded_from_truth = False
        self.waiting = ''  # what the initializer still needs, for diagnostics
        self.gap_bridges = 0
        self.gap_restarts = 0  # gaps longer than imu.max_bridge_s: the state was dropped
        # Lever arms from the navigation point (the IMU), body FRD; the sensors' axes.
        imu = config.imu.mounting
        self.mounts = {}
        for name, sensor in AIDING.items():
            mounting = getattr(sensor.config(config), 'mounting', None)
            if mounting is not None:
                self.mounts[name] = Mount(mounting.r_b_m(imu), mounting.R_b_s().T)
        self.r_b_base = -imu.r_b_m()  # where base_link's origin is, for the outputs
        self._lever = bool(self.r_b_base.any())
        # The body rate's covariance in the outputs: the gyro's white noise at its rate.
        self._P_omega_b = np.diag(np.broadcast_to(self.noise.gyro_arw ** 2, 3)
                                  * config.imu.rate_hz)
        self._P_omega_b.setflags(write=False)
        self._measurement_noise()
        self._thresholds = {}
        self._decays = {}
        self._map = None  # (datum, earth.NedFrame) of the last solution()

    def _measurement_noise(self):
        """Build the measurement noise models, and the model's in a manoeuvre, from ``config``."""
        m = self.config.model
        self.noise_models = {name: sensor.config(self.config).noise()
                             for name, sensor in AIDING.items()}
        self._white_scale = np.asarray(m.inflated_sigma_m_s) / np.asarray(m.sigma_m_s)
        self._white_floor = np.square(m.inflated_floor_m_s)

    def reconfigure(self, config):
        """Take a config whose live fields changed (gates, measurement noise: ``param(live=)``).

        The measurements from now on are gated and weighted with it; those already on the
        history keep what they were taken with. Other fields are read at construction: a
        change of one needs a new ``Fusion``.
        """
        self.config = config
        self._measurement_noise()

    # -- initialization -------------------------------------------------------------------

    @property
    def initialized(self):
        """True once a state exists."""
        return self.nominal is not None

    def initialize(self, t, nav, P=None, b_g=None, b_a=None):
        """Start from a ``NavState`` at time ``t`` (and optionally P and biases)."""
        zeros = np.zeros(3)
        self.nominal = eskf.Nominal(nav, zeros if b_g is None else np.asarray(b_g, float),
                                    zeros if b_a is None else np.asarray(b_a, float),
                                    zeros.copy(), zeros.copy(), np.zeros(4))
        self.t = float(t)
        self._imu_now = None
        self.P = self.config.initial_covariance() if P is None else np.array(P, dtype=float)
        self.history.clear()
        self._transported.clear()
        self.pending = []
        self._previous_imu = None
        self._last_imu = None
        self._started = False  # no IMU sample after the initial time integrated yet
        # The initial state is the first history step: measurements may follow at once.
        self.history.append(Step(self.t, None, self.nominal, self._anchor, 0.0))

    # -- covariance -----------------------------------------------------------------------

    @property
    def P(self):
        """Error-state covariance at the state's time (propagated from the anchor on demand)."""
        return self._covariance()[0]

    @P.setter
    def P(self, value):
        """Set the covariance at the state's time, from outside: a new anchor, unlinked."""
        self._set_P(value, link=False)

    def _covariance(self):
        """``(P, Φ)`` at the state's time: Φ from the anchor, None when it is the anchor's."""
        anchor, elapsed = self._anchor, self._elapsed
        if anchor is None:
            return None, None
        if elapsed == 0.0:
            return anchor.P, None
        cached_anchor, cached_elapsed, P, Phi = self._P_cache
        if cached_anchor is not anchor or cached_elapsed != elapsed:
            P, Phi = self._propagated(anchor, elapsed, self._imu_now)
            self._P_cache = (anchor, elapsed, P, Phi)
        return P, Phi

    def snapshot(self):
        """Return the state and its covariance, to come back to with ``restore``."""
        return self.nominal, self.P

    def restore(self, snapshot):
        """Return to a ``snapshot()``: the state, and its covariance as a new anchor."""
        self.nominal, self.P = snapshot

    def _set_P(self, value, gain=None, link=True):
        """Anchor ``value`` at the state's time.

        Linked to the last anchor unless ``link`` is False; ``gain`` is the ``(K, H)`` of the
        update that gave it.
        """
        previous, span, Phi = None, 0.0, None
        if link and self._anchor is not None:
            previous, span, Phi = self._anchor, self._elapsed, self._covariance()[1]
        self._anchor = Anchor(value, self.nominal, previous, span, Phi, gain)
        self._elapsed = 0.0

    def _process(self, anchor, imu_raw):
        """``(F, Qc)`` at the anchor's state, with this sample's specific force."""
        nominal = anchor.nominal
        process = self.processes[anchor.level or (False, False)]
        f = np.array([imu_raw[3] - nominal.b_a[0], imu_raw[4] - nominal.b_a[1],
                      imu_raw[5] - nominal.b_a[2]])
        return process.F(nominal, f), process.Qc

    def _propagated(self, anchor, elapsed, imu_raw):
        """``(P, Φ)``: ``anchor.P`` propagated over ``elapsed`` s, F at the anchor's state."""
        Phi, Qd = eskf.discretize(*self._process(anchor, imu_raw), elapsed)
        return eskf.predict(anchor.P, Phi, Qd), Phi

    def _reanchor(self):
        """Compute P at the state's time and anchor there."""
        if self._elapsed > 0.0:
            self._set_P(self.P)

    # -- IMU ------------------------------------------------------------------------------

    def imu(self, sample):
        """Advance with one IMU sample (``ImuSample``); reject bad or out-of-order ones."""
        stats = self.stats['imu']
        stats.received += 1
        values = (*np.asarray(sample.omega_ib_b, dtype=float).tolist(),  # a quarter of the
                  *np.asarray(sample.f_ib_b, dtype=float).tolist())  # cost of float() each
        if not (all(map(math.isfinite, values)) and math.isfinite(sample.t)):
            stats.reject('invalid', 'non-finite rate, specific force or stamp')
            return
        passed, wild = self._jumps.push(sample.t, values)
        for t, held in passed:
            self._imu(t, held)
        if wild:
            stats.reject('invalid', 'a lone stamp far ahead of the others (a wild stamp)')
            stats.notes['wild_stamps'] = self._jumps.wild

    def _imu(self, t, values):
        stats = self.stats['imu']
        if not self.initialized:
            self._last_imu = (t, values)
            return
        if not self.config.imu.earth_rate:
            values = strapdown.inertial_rate(self.nominal.nav, values)
        if not self._started:
            # Until a sample after the initial time: the latest one is held at it, from the
            # initial time to the first sample after it. Earlier ones are not integrated on
            # top of the initial state, nor do they set its clock back.
            if t <= self.t + 1e-9:
                if t >= self.t - 1e-9:
                    stats.accept()
                else:
                    stats.notes['before_start'] = stats.notes.get('before_start', 0) + 1
                self._last_imu = (self.t, values)
                self.history[-1].imu = values
                return
            if self._last_imu is None:
                self._last_imu = (self.t, values)
                self.history[-1].imu = values
            self._started = True
        t_last, last = self._last_imu
        dt = t - t_last
        if dt <= 0.0:
            stats.reject('stale', 'stamped at or before the previous sample')
            return
        stats.accept()
        stats.last_stamp = t
        # A gap is crossed in steps of the nominal period holding the last sample; each is a
        # history step, so measurements stamped inside the gap land at their own time, and
        # the covariance grows by what the held sample misses (``imu.gap_*``).
        n = 1
        if dt <= self.config.imu.gap_s:
            self._periods.append(dt)
        else:
            stats.notes['last_gap_s'] = round(dt, 3)
            if dt > self.config.imu.max_bridge_s:
                stats.note_trouble(f'a {dt:.1f}-s gap, beyond imu.max_bridge_s: the state is '
                                   'dropped, the filter starts again', t)
                self._lose(t, values, dt)
                return
            stats.note_trouble(f'a {dt:.1f}-s gap, bridged', t)
            self.gap_bridges += 1
            n = int(math.ceil(dt * self.config.imu.rate_hz))
        steps = strapdown.held_samples(self._previous_imu, last, values, n)
        for i, (previous, a, b) in enumerate(steps, 1):
            t_step = t_last + dt * i / n
            inflated = self._inflated(t_step)
            onset = inflated and not (self.history and self.history[-1].inflated)
            self._advance(previous, a, b, dt / n, inflated, n > 1, onset)
            self.t = t_step
            self.history.append(Step(t_step, b, self.nominal, self._anchor, self._elapsed,
                                      inflated, n > 1))
        self._previous_imu = last
        self._forget()
        self._last_imu = (t, values)
        self.t = t
        self._release_pending()

    def _lose(self, t, values, gap_s):
        """Drop the state after an IMU gap too long to bridge; ``Ingest`` starts it again."""
        self.gap_restarts += 1
        for measurement in self.pending:  # waited for the IMU: dropped with the state
            self.stats[measurement.name].reject('stale', 'dropped with the state after an '
                                                         'IMU gap beyond imu.max_bridge_s')
        self.nominal, self._anchor, self._elapsed = None, None, 0.0
        self._P_cache = (None, None, None, None)
        self.history.clear()
        self._transported.clear()
        self.pending = []
        self._previous_imu, self._last_imu, self._imu_now = None, (t, values), None
        self.t = t
        self.waiting = f'waiting for initialization after an IMU gap of {gap_s:.0f} s'

    def _corrected(self, values, nominal=None):
        """Return an IMU sample less the biases of ``nominal`` (the state's when None)."""
        nominal = self.nominal if nominal is None else nominal
        return strapdown.less_biases(values, nominal.b_g.tolist() + nominal.b_a.tolist())

    def _inflated(self, t):
        if not self.config.model.switching:
            return False
        level = self.noise_level
        if level.pitch_threshold_rad is not None:  # the fused pitch, at every IMU step
            nav = self.nominal.nav
            sine = 2.0 * (nav.qw * nav.qy - nav.qx * nav.qz)
            level.pitch(t, math.asin(max(-1.0, min(1.0, sine))))
        return level.inflated(t)

    def _advance(self, previous_raw, a_raw, b_raw, dt, inflated=False, bridged=False,
                 onset=False):
        """One IMU step of the nominal state; the covariance when a period is full.

        P is computed at the end of the step when ``covariance_period_s`` has elapsed since
        the anchor (every step with 0), before the step when the process noise changes.
        ``onset``: a manoeuvre starts with this step, and with it the manoeuvre's own error
        (``fusion.model.transient``): noise, so the anchor it makes is linked with no
        transition.
        """
        if onset and self._onset is not None:
            self._reanchor()
            self._set_P(self.P + self._onset)
        anchor, level = self._anchor, (inflated, bridged)
        if anchor.level is None or self._elapsed == 0.0:
            anchor.level = level
        elif anchor.level != level:
            self._reanchor()
            self._anchor.level = level
        nominal = self.nominal
        biases = (*nominal.b_g.tolist(), *nominal.b_a.tolist())
        nav = strapdown.step(nominal.nav, *strapdown.corrected_interval(
            previous_raw, a_raw, b_raw, biases, held=not self.config.imu.earth_rate), dt)
        self.nominal = self._decay(nav, dt, inflated)
        self._elapsed += dt
        self._imu_now = b_raw
        if self._elapsed >= self.config.covariance_period_s - 1e-9:
            self._reanchor()

    def _decay(self, nav, dt, inflated):
        """Nominal of the colored states follows their Markov means over ``dt``.

        The horizontal current also moves by its trend (``dt`` is far below its correlation
        time, so ``c_r dt`` is the exact step to first order), and the trend decays and turns.
        """
        key = (dt, inflated)  # the IMU period repeats: the factors are computed once per period
        factors = self._decays.get(key)
        if factors is None:
            if len(self._decays) > 1000:  # a jittery clock: do not grow without bound
                self._decays.clear()
            n = self.noises[inflated]
            factors = self._decays[key] = (
                math.exp(-dt / n.gyro_bias_tau_s), math.exp(-dt / n.accel_bias_tau_s),
                np.exp(-dt / np.asarray(n.model_tau_s)),
                np.exp(-dt / np.asarray(n.current_tau_s)),
                _turn(dt, n) if n.current_rate_sigma else None,
                np.exp(-dt / np.asarray(n.transient_tau_s)) if any(n.transient_sigma) else None)
        c = self.nominal
        current, trend = c.c * factors[3], c.cr
        if factors[4] is not None:
            current[:2] += trend * dt
            trend = factors[4] @ trend
        return eskf.Nominal(nav, c.b_g * factors[0], c.b_a * factors[1], c.m * factors[2],
                            current, c.dvl, c.hb, trend,
                            c.mt if factors[5] is None else c.mt * factors[5])

    # -- measurements -----------------------------------------------------------------------

    def dvl(self, sample):
        """Bottom-track velocity (``VelocitySample`` in the DVL frame, FRD)."""
        c = self.config.dvl
        if np.all(np.isfinite(sample.v)) and np.linalg.norm(sample.v) > c.max_speed_m_s:
            self.stats['dvl'].received += 1
            self.stats['dvl'].reject('invalid', 'faster than dvl.max_speed_m_s')
            return
        self._measure('dvl', sample)

    def depth(self, sample):
        """Depth of the pressure port (``DepthSample``)."""
        self._measure('depth', sample)

    def fix(self, sample):
        """Position fix (``FixSample``)."""
        self._measure('fix', sample)

    def heading(self, sample):
        """Compass attitude (``OrientationSample``); its heading is used."""
        if self.config.heading.enabled:
            self._measure('heading', sample)

    def water_velocity(self, sample, source='model'):
        """Model or network water-relative body velocity (``VelocitySample``)."""
        self._measure(source, sample)

    def actuators(self, sample):
        """Actuator positions (``ActuatorSample``); its ``rudder`` and ``shaft``: Algorithm 1.

        They are the effective rudder and shaft speed (``vehicle.effective_rudder``,
        ``effective_shaft``). Each is taken on its own: a message counts as applied when one
        of them was, and the other's being ignored (non-finite, stamped before the last) is
        counted in the notes (``rudder_ignored``, ``shaft_ignored``), as a missing rudder is
        (``no_rudder``); so is a message with a non-finite joint, which the adapter left out
        (``non_finite``).
        """
        stats = self.stats['actuators']
        stats.received += 1
        if sample.non_finite:
            stats.notes['non_finite'] = stats.notes.get('non_finite', 0) + 1
        rudder, shaft = sample.values.get('rudder'), sample.values.get('shaft')
        if rudder is None:  # a message without the fins (a thruster's own), or none mapped
            stats.notes['no_rudder'] = stats.notes.get('no_rudder', 0) + 1
            if shaft is None:
                return
        taken = False
        for name, value, take in (('rudder', rudder, self.noise_level.rudder),
                                  ('shaft', shaft, self.noise_level.shaft)):
            if value is None:
                continue
            if take(sample.t, value):
                taken = True
            else:
                stats.notes[f'{name}_ignored'] = stats.notes.get(f'{name}_ignored', 0) + 1
        if taken:
            stats.accept()
            stats.last_stamp = sample.t
        else:
            stats.reject('invalid', 'no finite rudder or shaft speed stamped after the previous')

    def _model(self, name, nominal, sample):
        """Return the ``aiding.Measurement`` of ``sample`` at ``nominal`` (``core.sensors``)."""
        sensor = AIDING[name]

        def rate():
            return np.array(self._corrected(self._imu_at(sample.t), nominal)[:3], dtype=float)
        return sensor.measure(nominal, sample, self.noise_models[name],
                              sensor.config(self.config), self.mounts.get(name), rate)

    def _imu_at(self, t):
        for step in reversed(self.history):
            if step.t <= t and step.imu is not None:
                return step.imu
        return self._last_imu[1] if self._last_imu else (0.0,) * 6

    def _finite(self, sample):
        for value in (getattr(sample, a, None) for a in ('v', 'depth', 'lat', 'lon', 'h',
                                                          'q_n_b')):
            if value is not None and not np.all(np.isfinite(value)):
                return False
        return math.isfinite(sample.t)

    def _measure(self, name, sample):
        stats = self.stats[name]
        stats.received += 1
        if not self.initialized:
            stats.reject('stale', 'before the filter initialized')
            return
        # NaN velocity is a DVL's "no bottom lock", but a stamp must always be a number.
        if not math.isfinite(sample.t) or (not SENSORS[name].velocity
                                           and not self._finite(sample)):
            stats.reject('invalid', 'non-finite value or stamp')
            return
        if getattr(sample, 'cov_error', ''):  # taken with the configured noise
            stats.covariance_invalid += 1
            if not stats.covariance_error:  # said once
                self._log(name, WARN, f'malformed covariance, taken with the configured noise: '
                                      f'{sample.cov_error}')
            stats.covariance_error = sample.cov_error
        measurement = TimelineEntry(name, sample, AIDING[name].config(self.config).gate)
        if sample.t > self.t + 1e-9:  # ahead of the IMU: wait until it gets there
            if len(self.pending) >= self.history.maxlen:
                stats.reject('stale', 'the IMU stopped: too many waiting for it')
                return
            self.pending.append(measurement)  # health counts it pending, its stamp once placed
            return
        index = self._place(measurement)
        if index is None:
            return
        if self.config.delayed == 'replay':
            self._replay(index, [measurement])
        else:
            self._incorporate(index, measurement)

    # -- the update -------------------------------------------------------------------------

    def _threshold(self, gate, dim):
        key = (gate.probability, dim)
        if key not in self._thresholds:
            self._thresholds[key] = chi_square.quantile(gate.probability, dim)
        return self._thresholds[key]

    def _try(self, measurement, count, step, nominal, P):
        """Predict and gate one measurement at history ``step``, whose state is ``nominal, P``.

        Return ``(m, R, S, action, inflation)`` to apply (``S`` None when ``R`` is not the
        measurement's own), or None. The measurement is predicted from the state carried from
        the step to its own stamp (``_at_stamp``). When it is first tried (``count``), the
        sensor's ``SensorConsistency`` decides what is done with it, and that is remembered: a
        history re-run re-initializes again where it did, and gates the others anew.
        """
        name, sample, gate = measurement.name, measurement.sample, measurement.gate
        stats = self.stats[name]
        m = self._model(name, self._at_stamp(nominal, step, sample.t), sample)
        if m is None:
            if count:  # NaN velocity (no bottom lock) or a fix without a fix: nothing to use
                stats.notes['unusable'] = stats.notes.get('unusable', 0) + 1
            return None
        if step is not None and step.inflated and AIDING[name].water:  # Algorithm 1
            R = m.R * np.outer(self._white_scale, self._white_scale)
            m = m._replace(R=R + np.diag(np.maximum(self._white_floor - R.diagonal(), 0.0)))
        S, nis = eskf.innovation(P, m.y, m.H, m.R)
        threshold = self._threshold(gate, len(m.y))
        if count:
            measurement.action = self.consistency[name].judge(sample.t, m.y, S, nis, threshold)
            stats.last_nis = nis
        action, inflation = measurement.action or ('apply', 1.0)  # never judged: a bench
        if action in ('apply', 'reject') and nis > threshold:  # a re-run gates again
            if count:
                stats.reject('gate', 'innovation outside the gate')
            return None
        if action == 'reacquire':  # accepted with the noise inflated to the gate
            return m, m.R + max(nis / threshold - 1.0, 0.0) * S, None, action, inflation
        return m, m.R, S, action, inflation

    def _apply(self, measurement, count, step=None):
        """Gate and apply one measurement at the current state, that of history ``step``."""
        P = self.P
        tried = self._try(measurement, count, step, self.nominal, P)
        if tried is None:
            return
        m, R, S, action, inflation = tried
        reinitialized = action in ('reset', 'restart')
        if reinitialized:
            P = self._reinitialized(P, measurement.name, m, action == 'restart', inflation)
            S = None
        update = eskf.correct(P, m.y, m.H, R, S)
        if self._relinearize(update.dx):
            update, m = self._iterate(measurement, step, P, R, update, m)
        self.nominal = eskf.inject(self.nominal, update.dx)
        # A re-initialization cuts the chain of transitions: the covariance is made anew.
        self._set_P(update.P, (update.K, m.H), link=not reinitialized)
        if count:
            self._accepted(measurement.name, action)

    @staticmethod
    def _relinearize(dx):
        v, att = RELINEARIZE
        return np.abs(dx[L.v]).max() > v or np.abs(dx[L.att]).max() > att

    def _iterate(self, measurement, step, P, R, update, m):
        """Linearize again where the update moved the state; return the last ``(update, m)``.

        The first velocity a filter started at rest takes is the vehicle's speed: predicted at
        zero velocity its Jacobian has no heading term, and the update then claims to know the
        water-relative velocity's cross component whatever the heading. The next sample, with
        the heading term, turns that into a heading known to a hundredth of a degree, which no
        sensor measured. The iterated EKF (Bell & Cathey 1993) predicts the measurement again
        at the corrected state ``x_i = x ⊞ dx_i`` and solves for ``dx_{i+1} = K_i (y_i +
        H_i dx_i)`` from the same prior ``P``: a Gauss-Newton step on the posterior.
        """
        name, sample = measurement.name, measurement.sample
        for _ in range(ITERATIONS):
            at = self._model(name, self._at_stamp(eskf.inject(self.nominal, update.dx), step,
                                                  sample.t), sample)
            if at is None:
                break
            new = eskf.correct(P, at.y + at.H @ update.dx, at.H, R)
            step_dx, update, m = new.dx - update.dx, new, at
            sigma = np.sqrt(np.maximum(update.P.diagonal(), 1e-30))
            if np.all(np.abs(step_dx) <= CONVERGED * sigma):
                break
        return update, m

    def _accepted(self, name, action):
        stats = self.stats[name]
        stats.accept()
        if action != 'apply':
            stats.notes[action] = stats.notes.get(action, 0) + 1

    def _log(self, sensor, level, text):
        """Keep an event of ``sensor`` at the filter's time (a re-initialization, an ERROR).

        ``event_count`` counts every one, so that a node can log those it has not yet.
        """
        self.events.append((self.t, sensor, level, text))
        self.event_count += 1

    def _at_stamp(self, nominal, step, t):
        """Return ``nominal``, at history ``step``, carried to ``t`` (its IMU sample held).

        A measurement goes onto the IMU step at or before its stamp; at 100 Hz that is at
        most 10 ms early, at an AHRS's 2 Hz up to half a second: a fix 0.7 m, a depth
        several cm off at 1.5 m/s. The error state is the same over so short a time.
        """
        if step is None or step.imu is None or t - step.t <= EXTRAPOLATE_S:
            return nominal
        a = self._corrected(step.imu, nominal)
        return nominal._replace(nav=strapdown.step(nominal.nav, a, a, a, t - step.t))

    def _reinitialized(self, P, name, m, restart, inflation):
        """``P`` with what ``name`` observes re-initialized: ready to take it as it is.

        The innovations showed the covariance ``inflation`` times too small: that of the
        navigation states (``NAVIGATION``: position, velocity, attitude, IMU biases) is
        scaled by that, correlations kept, so that those which took the error (a heading that
        explained a velocity) can give it back; the calibration states (DVL, compass, model
        error, current) are learnt over long times and keep theirs. The observed states
        (``OBSERVES``) then lose their cross-covariances and get a variance much larger than
        the innovation's, so the update that follows puts them at the measurement with its
        noise. A restart also returns the navigation states to at least their initial
        covariance, uncorrelated, as after a fresh start.
        """
        scale = np.ones(L.size)
        scale[NAVIGATION] = math.sqrt(inflation)
        P = P * np.outer(scale, scale)
        if restart:
            initial = self.config.initial_covariance().diagonal()[NAVIGATION]
            variances = np.maximum(P.diagonal()[NAVIGATION], initial)
            P[NAVIGATION, :] = 0.0
            P[:, NAVIGATION] = 0.0
            P[NAVIGATION, NAVIGATION] = np.diag(variances)
        observed = OBSERVES[name]
        variance = P.diagonal()[observed] + 100.0 * float(m.R.diagonal().max()) + \
            4.0 * float(m.y @ m.y)
        P[observed, :] = 0.0
        P[:, observed] = 0.0
        P[observed, observed] = np.diag(variance)
        return P

    # -- outputs ----------------------------------------------------------------------------

    def _omega_eb_b(self):
        """Body rate w.r.t. the earth at the last IMU sample (rad/s, FRD, bias-corrected)."""
        if self._last_imu is None:
            return np.zeros(3)
        nav = self.nominal.nav
        return np.array(self._corrected(self._last_imu[1])[:3]) - nav.R_n_b.T @ \
            aiding.omega_in_n(nav)

    def base_link(self):
        """``(lat, lon, h, v_eb_n, P)`` of base_link's origin; ``P`` of ``[δp, φ]`` (6, 6).

        The filter navigates the IMU; what it reports is base_link, ``r_b_base`` from it:
        ``p + R r``, ``v + R (ω × r)``, and ``δp_base = δp - S(R r) φ`` for the covariance.
        """
        nav = self.nominal.nav
        lat, lon, h, v_n = nav.lat, nav.lon, nav.h, nav.v_eb_n
        pose = self.P[_POSE]
        if self._lever:
            lever_n = nav.R_n_b @ self.r_b_base
            lat, lon, h = earth.ned_to_geodetic(lever_n, earth.Datum(lat, lon, h))
            v_n = v_n + nav.R_n_b @ np.cross(self._omega_eb_b(), self.r_b_base)
            J = np.eye(6)
            J[:3, 3:] = -frames.skew(lever_n)
            pose = J @ pose @ J.T
        return float(lat), float(lon), float(h), v_n, pose

    def solution(self, datum, base=None):
        """``NavSolution`` of base_link in the map frame of ``datum`` (position relative to it).

        ``base``: what ``base_link()`` returned now, if the caller has it.
        """
        nav = self.nominal.nav
        if self._map is None or self._map[0] != datum:
            self._map = (datum, earth.NedFrame(datum))
        lat, lon, h, v_n, pose = base or self.base_link()
        p_n = self._map[1](lat, lon, h)
        return NavSolution(t=self.t, p_n=p_n, v_eb_n=v_n, q_n_b=nav.q_n_b,
                           omega_eb_b=self._omega_eb_b(), P_pose=pose,
                           P_v_n=self.P[L.v, L.v].copy(),
                           P_omega_b=self._P_omega_b)

    def current(self):
        """Return the current estimate (NED m/s) and its covariance."""
        return self.nominal.c.copy(), self.P[L.c, L.c].copy()

    def biases(self):
        """Gyro (rad/s) and accelerometer (m/s²) bias estimates, body FRD."""
        return self.nominal.b_g.copy(), self.nominal.b_a.copy()

    def health(self, now):
        """``HealthStatus`` per input and for the filter, at time ``now`` (s).

        A sensor is an ERROR when every one of its messages (at least ``ALL_REJECTED``) was
        rejected, and WARN while it is rejected, while its windowed NIS is above its band,
        after a re-initialization until it has been consistent again for a window, or when
        its messages' covariances are malformed. The filter is at least as bad as its worst
        primary aiding sensor (DVL, depth, fixes): it has lost what holds it.
        """
        out, worst = [], (OK, 'ok')
        pending = Counter(measurement.name for measurement in self.pending)
        for name, s in self.stats.items():
            if s.received == 0:
                continue
            level, problems = OK, []
            if s.received >= ALL_REJECTED and s.rejected == s.received:
                level = ERROR
                problems.append(f'every message rejected: {s.reason}')
            elif s.unusable_in_a_row >= ALL_REJECTED:
                level = ERROR
                problems.append(f'the latest messages all rejected: {s.reason}')
            elif s.consecutive_rejections:
                level = WARN
                problems.append(f'rejected in a row: {s.reason}')
            elif s.rejected and s.applied == 0:
                level = WARN
                problems.append(f'none applied: {s.reason}')
            if s.troubled(now) and not problems:  # not again what its rejections say
                level = max(level, WARN)
                problems.append(s.trouble)
            age = float('nan') if s.last_stamp is None else now - s.last_stamp
            values = {'received': s.received, 'applied': s.applied,
                      'rejected_invalid': s.rejected_invalid, 'rejected_gate': s.rejected_gate,
                      'rejected_stale': s.rejected_stale,
                      'rejected_ahead': s.rejected_ahead, 'rejected_in_a_row':
                      s.consecutive_rejections + s.unusable_in_a_row,
                      'pending': pending.get(name, 0), 'troubles_in_episode': s.troubles,
                      'last_nis': s.last_nis, 'age_s': age, **s.notes}
            consistency = self.consistency.get(name)
            if consistency is not None:
                consistent, message = consistency.status()
                if consistent != OK:
                    level = max(level, consistent)
                    problems.append(message)
                values.update({'nis_per_dof': consistency.window.mean(),
                               'reinitialized': consistency.resets,
                               'restarts': consistency.restarts})
            if s.covariance_invalid:
                level = max(level, WARN)
                problems.append(f'malformed covariance, taken with the configured noise: '
                                f'{s.covariance_error}')
                values['covariance_invalid'] = s.covariance_invalid
            if name == 'imu' and self._periods:
                values['rate_hz'] = rate = 1.0 / float(np.median(self._periods))
                nominal = self.config.imu.rate_hz
                if abs(rate - nominal) > RATE_TOLERANCE * nominal:
                    level = max(level, WARN)
                    problems.append(f'{rate:.3g} Hz by its stamps, but imu.rate_hz is '
                                    f'{nominal:g}')
            message = '; '.join(problems) or 'ok'
            if name in OBSERVES and level > worst[0]:
                worst = (level, f'{name}: {message}')
            out.append(HealthStatus(f'fusion: {name}', level, message, values))
        gaps = {'imu_gaps_bridged': self.gap_bridges, 'restarts_after_gap': self.gap_restarts}
        if self.initialized:
            eig = float(np.linalg.eigvalsh(self.P).min())
            finite = bool(np.all(np.isfinite(self.P)))
            level, message = worst if finite and eig > 0.0 else \
                (ERROR, 'covariance not positive definite')
            sigma_h = math.sqrt(float(np.trace(self.P[L.p, L.p][:2, :2])))
            out.append(HealthStatus('fusion: filter', level, message,
                                    {'min_eigenvalue': eig, 'horizontal_sigma_m': sigma_h,
                                     **gaps, 'reinitializations': sum(
                                         c.resets + c.restarts
                                         for c in self.consistency.values()),
                                     'model_noise': 'inflated' if self.history and
                                     self.history[-1].inflated else 'nominal',
                                     'seeded_from_truth': self.seeded_from_truth}))
        else:
            out.append(HealthStatus('fusion: filter', WARN, self.waiting or
                                    'waiting for initialization', gaps))
        return out
