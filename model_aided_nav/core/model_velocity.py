"""The vehicle model as a velocity sensor: what vehicle_model_node and ``run --aiding model`` run.

``ModelVelocity`` integrates the 3-DOF model (``core.vehicle``) from one actuator sample to the
next, with the fused attitude (roll and pitch for the restoring terms, the yaw rate measured),
and emits the water-relative body velocity ``[u_r, v_r, 0]`` and yaw rate at a fixed rate,
with the covariance the vehicle file states (identification's validation error).

Deterministic whatever the arrival order: an actuator sample waits until a fused state stamped
at or after it has arrived, and is then computed with the latest fused state stamped at or
before it. A gap longer than ``max_gap_s`` (or a first sample) starts the model again: from
the fused velocity through the water (with the latest fused current stamped before it) when
the filter knows it, else from the model's equilibrium for the actuators, once the next sample
confirms the gap: a lone actuator sample stamped that far ahead is a wild stamp, dropped
(``core.stamps``). Nothing raises: a bad sample is rejected and counted in ``stats``.
"""

import bisect
from collections import deque
from dataclasses import dataclass
import math

import numpy as np

from model_aided_nav.core import frames
from model_aided_nav.core.config import param
from model_aided_nav.core.stamps import ForwardJumps
from model_aided_nav.core.types import VelocitySample
from model_aided_nav.core.vehicle import Inputs, KineticModel, ModelInputError, actuator_inputs

UNMODELLED_VAR = 1e6
"""Variance (rad/s)² written for the roll and pitch rates the model does not output."""


def _finite(*vectors):
    """Whether every value of these vectors is a finite number.

    In floats: at 10 Hz on 3- and 4-vectors, numpy's ``isfinite`` and ``all`` cost twenty
    times as much.
    """
    values = []
    for v in vectors:
        values += np.asarray(v, dtype=float).ravel().tolist()
    return all(map(math.isfinite, values))


@dataclass(frozen=True, kw_only=True)
class ModelVelocityConfig:
    """How the model is run as a velocity sensor."""

    rate_hz: float = param(1.0, unit='Hz', lo=0.01, hi=100.0,
                           doc='model/velocity output rate (the model runs at the actuator rate)')
    max_gap_s: float = param(1.0, unit='s', lo=0.01, hi=60.0,
                             doc='an actuator gap longer than this restarts the model')
    wait_s: float = param(2.0, unit='s', lo=0.0, hi=60.0,
                          doc='how long (stamp time) an actuator sample waits for the fused state')
    start_sigma_m_s: float = param(0.1, unit='m/s', lo=0.0,
                                   doc='start from the fused velocity when its 1σ is below '
                                   "this, else from the model's equilibrium for the actuators")
    sigma_r_rad_s: float = param(0.002, unit='rad/s', lo=0.0,
                                 doc='1σ of the yaw rate output (the fused rate it follows)')


@dataclass
class Counters:
    """Per-input counts for diagnostics."""

    received: int = 0
    applied: int = 0
    invalid: int = 0
    stale: int = 0
    dropped_waiting: int = 0


class ModelVelocity:
    """Actuators + fused state + fused current -> ``model/velocity`` (``VelocitySample``)."""

    HISTORY = 64  # fused states kept for look-up by stamp (6 s at 10 Hz)

    def __init__(self, params, config=ModelVelocityConfig()):
        self.config = config
        self.spec = params.model
        self.model = KineticModel(params)
        s = self.spec
        self.cov_v = np.diag(np.square(s.sigma_m_s))
        self.cov_omega = np.diag([UNMODELLED_VAR, UNMODELLED_VAR, config.sigma_r_rad_s ** 2])
        self.states = deque(maxlen=self.HISTORY)  # (t, NavSolution), increasing t
        self.currents = deque(maxlen=self.HISTORY)  # (t, v_c_n)
        self.pending = []  # actuator samples (t, seq, sample), sorted
        self._seq = 0
        self.last = None  # (t, nu_r, Inputs, r) of the last applied actuator sample
        self._jumps = ForwardJumps(config.max_gap_s)
        self.next_output_t = None
        self.stats = {name: Counters() for name in ('actuators', 'state', 'current')}
        self.restarts = 0
        self.out_of_range = {'propeller': 0, 'rudder': 0}
        self.last_error = ''

    # inputs -----------------------------------------------------------------------------

    def state(self, nav):
        """Take a fused state (``NavSolution``); return the outputs it releases."""
        c = self.stats['state']
        c.received += 1
        if not (math.isfinite(nav.t) and _finite(nav.q_n_b, nav.v_eb_n, nav.omega_eb_b)):
            c.invalid += 1
            return []
        if self.states and nav.t <= self.states[-1][0]:
            c.stale += 1
            return []
        c.applied += 1
        self.states.append((nav.t, nav))
        return self._release()

    def current(self, sample):
        """Take a fused current (``VelocitySample``, NED m/s)."""
        c = self.stats['current']
        c.received += 1
        if not (math.isfinite(sample.t) and np.all(np.isfinite(sample.v))):
            c.invalid += 1
            return
        if self.currents and sample.t <= self.currents[-1][0]:
            c.stale += 1
            return
        c.applied += 1
        self.currents.append((sample.t, np.asarray(sample.v, dtype=float)))

    def actuators(self, sample):
        """Take an ``ActuatorSample``; return the outputs it releases."""
        c = self.stats['actuators']
        c.received += 1
        try:
            if not math.isfinite(sample.t):
                raise ModelInputError('non-finite stamp')
            actuator_inputs(self.spec, sample.values)
        except ModelInputError as err:
            c.invalid += 1
            self.last_error = str(err)
            return []
        passed, wild = self._jumps.push(sample.t, sample)
        taken = False
        for t, held in passed:
            if self.last is not None and t <= self.last[0]:
                c.stale += 1
                continue
            self._seq += 1
            bisect.insort(self.pending, (t, self._seq, held))
            taken = True
        if wild:
            c.invalid += 1
            self.last_error = 'an actuator stamp far ahead of the others (dropped)'
        return self._release() if taken else []

    # model ------------------------------------------------------------------------------

    def _latest(self, history, t, before=False):
        """Return the entry of ``history`` stamped last at (unless ``before``) or before ``t``."""
        stamps = [entry[0] for entry in history]
        i = bisect.bisect_left(stamps, t) if before else bisect.bisect_right(stamps, t)
        return history[i - 1][1] if i else None

    def _release(self):
        outputs = []
        newest = self.states[-1][0] if self.states else -math.inf
        newest_actuator = self.pending[-1][0] if self.pending else -math.inf
        while self.pending:
            t, _, sample = self.pending[0]
            nav = self._latest(self.states, t)
            if newest < t:  # the fused state at t is still to come
                if newest_actuator - t <= self.config.wait_s:
                    break
                nav = None
            self.pending.pop(0)
            if nav is None:
                self.stats['actuators'].dropped_waiting += 1
                continue
            if self.last is not None and t <= self.last[0]:
                self.stats['actuators'].stale += 1
                continue
            output = self._apply(t, sample, nav)
            if output is not None:
                outputs.append(output)
        return outputs

    def _apply(self, t, sample, nav):
        rudder, shafts = actuator_inputs(self.spec, sample.values)
        roll, pitch = frames.roll_pitch_floats(*np.asarray(nav.q_n_b, dtype=float).tolist())
        r = float(nav.omega_eb_b[2])
        inputs = Inputs(rudder, shafts, roll, pitch)
        last = self.last
        nu_r = None
        if last is not None and t - last[0] <= self.config.max_gap_s:
            try:
                nu_r = self.model.step(last[1], last[2], t - last[0], r_measured=(last[3], r))
            except ModelInputError as err:
                self.last_error = str(err)
            if nu_r is not None and not (_finite(nu_r) and abs(nu_r[0]) < 20.0):
                self.last_error = f'model diverged at t={t:.2f}: {nu_r}'
                nu_r = None
        if nu_r is None:
            nu_r = self._start(t, nav, inputs, r)
            self.restarts += 1
        self.last = (t, nu_r, inputs, r)
        self.stats['actuators'].applied += 1
        self._check_range(rudder, shafts)
        if self.next_output_t is not None and t < self.next_output_t:
            return None
        period = 1.0 / self.config.rate_hz
        self.next_output_t = (math.floor(t / period + 1e-9) + 1) * period
        return VelocitySample(t=t, v=np.array([nu_r[0], nu_r[1], 0.0]), cov_v=self.cov_v,
                              omega=np.array([0.0, 0.0, r]), cov_omega=self.cov_omega)

    def _start(self, t, nav, inputs, r):
        """Return the initial ``nu_r`` at ``t``.

        The fused velocity through the water if the filter knows it well enough (a restart
        after a gap), else the model's own equilibrium for the actuators (at start-up the
        filter's velocity is what the model is there to provide).
        """
        P = nav.P_v_n
        if P is not None and np.all(np.isfinite(P)) and \
                math.sqrt(max(float(np.max(np.diag(P))), 0.0)) <= self.config.start_sigma_m_s:
            # Strictly before: a current stamped with the state that releases this sample may
            # arrive after it (another topic), one stamped earlier came with an earlier state.
            current = self._latest(self.currents, t, before=True)
            c_n = np.zeros(3) if current is None else current
            R_n_b = frames.quat_to_rotmat(nav.q_n_b)
            v_b = R_n_b.T @ (np.asarray(nav.v_eb_n, dtype=float) - c_n)
            return np.array([v_b[0], v_b[1], r])
        guess = np.array([self.model.steady_surge(inputs.shafts()), 0.0, r])
        return self.model.settled(guess, inputs, r)

    def _check_range(self, rudder, shafts):
        s = self.spec
        if s.propeller_range_rad_s is not None:
            lo, hi = s.propeller_range_rad_s
            if any(not lo <= w <= hi for w in shafts):
                self.out_of_range['propeller'] += 1
        if s.rudder_range_rad is not None:
            lo, hi = s.rudder_range_rad
            if not lo <= rudder <= hi:
                self.out_of_range['rudder'] += 1

    def health(self):
        """Counters for diagnostics (flat name -> value)."""
        out = {f'{name}.{k}': v for name, c in self.stats.items() for k, v in vars(c).items()}
        out.update({'restarts': self.restarts, 'pending': len(self.pending),
                    'out_of_range.propeller': self.out_of_range['propeller'],
                    'out_of_range.rudder': self.out_of_range['rudder'],
                    'current_known': bool(self.currents)})
        if self.last_error:
            out['last_error'] = self.last_error
        return out
