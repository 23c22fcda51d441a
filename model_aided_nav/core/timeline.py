"""The filter's timeline: IMU steps in a bounded history, measurements placed on it, late ones.

Every IMU step stores its state in a bounded history. A measurement is applied at the IMU
step at or before its stamp. One that arrives after later IMU samples (a USBL fix stamped
seconds before it arrives, a DVL sample 50 ms late) is predicted from the state of its own
step, and its correction carried to the present by the error-state transition (``delayed:
transport``, Larsen et al. 1998), or the history after it is re-propagated, re-applying the
measurements that were applied there (``delayed: replay``: exact, and as costly as the IMU
steps it re-runs); one older than the history is rejected and counted. A measurement stamped
ahead of the IMU waits in ``pending`` until the IMU reaches it.

``Timeline`` is the part of ``core.fusion.Fusion`` that keeps the history, the waiting
measurements and the transported corrections. The rest of the filter (the state and its
covariance anchors, the IMU step, the update) is ``Fusion``'s; the two meet in ``_advance``
(one IMU step), ``_apply`` and ``_try`` (one update at a step), and ``_process``,
``_propagated``, ``_covariance`` and ``_set_P`` (the covariance from an anchor).
"""

from collections import deque

import numpy as np

from model_aided_nav.core import eskf

L = eskf.LAYOUT
TRANSPORT_INFORMATION = 10.0
"""A delayed measurement whose predicted variance (trace of H P Hᵀ + R) is more than this
many times its own noise's re-runs the history instead of being transported (measured on a
survey: 1.05-1.4 in steady state, 47 to 10⁷ after an IMU stall)."""


class TimelineEntry:
    """A measurement on the timeline, and what was decided for it when it was first tried.

    ``action`` is None until then, and afterwards ``SensorConsistency.judge``'s ``(action,
    inflation)``: a history re-run repeats a re-initialization (so that a re-run does not
    undo it) and gates the rest again.
    """

    __slots__ = ('name', 'sample', 'gate', 'action')

    def __init__(self, name, sample, gate):
        self.name, self.sample, self.gate, self.action = name, sample, gate, None


class Anchor:
    """Where the covariance was last computed: ``P`` with the nominal state at that time.

    The covariance of a later time is ``Φ P Φᵀ + Qd`` over the time elapsed since, with one
    ``F`` built at ``nominal`` (``Fusion._propagated``). ``level`` is the process noise of the
    steps that follow, ``(inflated, bridged)`` (None until the first one).

    The anchors link back to one another with the error-state transition between them, for
    the delayed measurements (``Fusion._transition``): ``previous`` (None where the chain is
    cut: a covariance set from outside, a re-initialization, the history's start), ``span``
    (seconds from it), ``Phi`` over that span (None for none), and ``gain`` ``(K, H)`` of the
    update made here (the error after it is ``(I - K H)`` that before), or None.
    """

    __slots__ = ('P', 'nominal', 'level', 'previous', 'span', 'Phi', 'gain')

    def __init__(self, P, nominal, previous=None, span=0.0, Phi=None, gain=None):
        self.P, self.nominal, self.level = P, nominal, None
        self.previous, self.span, self.Phi, self.gain = previous, span, Phi, gain


class Transported:
    """A delayed measurement's correction, applied at ``t_applied``, of the step at ``t``.

    The history steps between the two were stored before it: a later measurement stamped
    there is predicted with ``dx`` and ``dP`` (the correction to the error and the covariance
    at the step ``anchor, elapsed, imu``) carried to its own step (``Fusion._state_at``).
    """

    __slots__ = ('t', 'anchor', 'elapsed', 'imu', 'dx', 'dP', 't_applied')

    def __init__(self, step, dx, dP, t_applied):
        self.t, self.anchor, self.elapsed, self.imu = step.t, step.anchor, step.elapsed, \
            step.imu
        self.dx, self.dP, self.t_applied = dx, dP, t_applied


class Step:
    """One IMU step of the history: the state after the step, before its measurements.

    Its covariance is ``anchor`` propagated over ``elapsed`` seconds. ``inflated`` is the
    noise level (Algorithm 1) in force over the step, ``bridged`` whether it bridges a gap.
    """

    __slots__ = ('t', 'imu', 'nominal', 'anchor', 'elapsed', 'measurements', 'inflated',
                 'bridged')

    def __init__(self, t, imu, nominal, anchor, elapsed, inflated=False, bridged=False):
        self.t, self.imu, self.nominal = t, imu, nominal
        self.anchor, self.elapsed = anchor, elapsed
        self.measurements = []
        self.inflated, self.bridged = inflated, bridged


class Timeline:
    """The history of a ``Fusion`` and how a measurement is placed and applied on it."""

    def __init__(self, length):
        """Keep the last ``length`` IMU steps (``Step``)."""
        self.history = deque(maxlen=length)
        self.pending = []  # TimelineEntry stamped ahead of the IMU, waiting for it
        self._transported = deque()  # Transported, oldest first

    def _forget(self):
        """Let go of what the history no longer reaches: anchors before it, old corrections.

        A delayed correction whose step left the history is dropped: a measurement older
        than the history, delayed past it, would still have wanted it.
        """
        self.history[0].anchor.previous = None
        transported, start = self._transported, self.history[0].t
        while transported and (transported[0].t < start or transported[0].t_applied <= start):
            transported.popleft()

    def _release_pending(self):
        """Insert the measurements that were stamped ahead of the IMU, now that it caught up.

        One still more than ``max_ahead_s`` ahead is rejected: the IMU came on without
        reaching it, so its clock is ahead of the IMU's.
        """
        if not self.pending:
            return
        due, waiting, limit = [], [], self.t + self.config.max_ahead_s
        for m in self.pending:
            if m.sample.t <= self.t:
                due.append(m)
            elif m.sample.t > limit:
                self.stats[m.name].reject('ahead', 'stamped more than max_ahead_s ahead of '
                                                   "the IMU (a clock ahead of the vehicle's)")
            else:
                waiting.append(m)
        self.pending = waiting
        if not due:
            return
        # In stamp order, so that each sensor's last stamp is its newest. One that an IMU gap
        # longer than the history pushed out is stale.
        due.sort(key=lambda m: m.sample.t)
        placed = [(i, m) for i, m in ((self._place(m), m) for m in due) if i is not None]
        if not placed:
            return
        if self.config.delayed == 'replay':
            self._replay(min(i for i, _ in placed), due)
        else:
            for index, measurement in placed:
                self._incorporate(index, measurement)

    # -- the history ------------------------------------------------------------------------

    def _place(self, measurement):
        """Put a measurement on the history step of its stamp; return the step's index.

        None, counted stale, when the stamp is older than the history.
        """
        stats, t = self.stats[measurement.name], measurement.sample.t
        if t < self.history[0].t:
            stats.reject('stale', f'older than the {self.config.history_s:g}-s history')
            return None
        stats.last_stamp = t
        index = self._index_at(t)
        self.history[index].measurements.append(measurement)
        return index

    def _index_at(self, t):
        """Index of the last history step at or before ``t`` (bisection)."""
        lo, hi = 0, len(self.history) - 1
        if self.history[hi].t <= t:
            return hi
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if self.history[mid].t <= t:
                lo = mid
            else:
                hi = mid - 1
        return lo

    def _replay(self, index, due):
        """Re-run the history from step ``index`` (``delayed: replay``).

        The measurements in ``due`` are new (their outcome is counted); the others were
        counted when first applied.
        """
        due_ids = {id(m) for m in due}
        step = self.history[index]
        self.nominal, self._anchor, self._elapsed = step.nominal, step.anchor, step.elapsed
        self._imu_now = step.imu
        self._apply_at(index, due_ids)
        self._run_on(index, due_ids, keep=False)

    def _apply_at(self, i, due_ids, keep=False):
        """Apply the measurements of history step ``i`` at the state, in stamp order.

        ``due_ids``: those new (counted); ``keep``: store the state after them at the step.
        """
        step = self.history[i]
        for measurement in sorted(step.measurements, key=lambda m: m.sample.t):
            self._apply(measurement, count=id(measurement) in due_ids, step=step)
        if keep:
            self._keep(step)

    def _run_on(self, index, due_ids, keep):
        """From the state at history step ``index``, advance and apply again to the end."""
        for i in range(index + 1, len(self.history)):
            step, before = self.history[i], self.history[i - 1]
            previous = self.history[i - 2].imu if i >= 2 else None
            self._advance(previous, before.imu, step.imu, step.t - before.t, step.inflated,
                          step.bridged, step.inflated and not before.inflated)
            self._keep(step)
            self._apply_at(i, due_ids, keep)

    # -- delayed measurements (``delayed: transport``) ---------------------------------------
    #
    # A history step holds the state after the measurements applied there so far. A
    # measurement at an earlier step than the latest is predicted from that step's state, its
    # gain taken with the covariance there, and the correction carried to the present by the
    # error-state transition M between the two, the updates made in between included
    # (Larsen, Andersen, Thomsen and Poulsen 1998): δx_now = M K ν, P_now -= M (K S Kᵀ) Mᵀ.
    # The steps in between keep their states; the correction is recorded, so that a later
    # measurement stamped there is predicted with it (``_state_at``). Where the transition is
    # not known (a re-initialization or a covariance set from outside in between) or P would
    # lose its positive definiteness, for a measurement that re-initializes, and for one that
    # tells much more than the filter knows (``TRANSPORT_INFORMATION``), the history is re-run
    # from the step instead, as ``replay`` does.

    def _incorporate(self, index, measurement):
        """Apply a new measurement placed on history step ``index``."""
        step = self.history[index]
        if index == len(self.history) - 1:  # the present: no transport
            self._apply(measurement, count=True, step=step)
            self._keep(step)
            return
        nominal, P = self._state_at(step)
        tried = self._try(measurement, True, step, nominal, P)
        if tried is None:
            return
        m, R, S, action, inflation = tried
        # One that tells much more than the filter knows (after a gap, at the start) moves the
        # state too far for one linearization: the intermediate updates are made again.
        if S is None:
            S = eskf.innovation_covariance(P, m.H, R)
        M = None if action in ('reset', 'restart') or \
            np.trace(S) > TRANSPORT_INFORMATION * np.trace(R) else self._transition(step)
        if M is not None:
            update = eskf.correct(P, m.y, m.H, R, S)
            dP = P - update.P
            P_now = self.P - M @ dP @ M.T
            P_now = 0.5 * (P_now + P_now.T)
            try:
                np.linalg.cholesky(P_now)
            except np.linalg.LinAlgError:
                M = None
        if M is None:
            self._rerun(index, nominal, P, measurement)
        else:
            self.nominal = eskf.inject(self.nominal, M @ update.dx)
            # As an update of the error now, for the transitions of later ones: gain M K
            # and measurement matrix H M⁻¹ (the error at the step is M⁻¹ that now).
            self._set_P(P_now, (M @ update.K, np.linalg.solve(M.T, m.H.T).T))
            self._keep(self.history[-1])
            self._transported.append(Transported(step, update.dx, dP, self.t))
        self._accepted(measurement.name, action)

    def _keep(self, step):
        """Store the state, after what was applied there, at history ``step`` (the latest)."""
        step.nominal, step.anchor, step.elapsed = self.nominal, self._anchor, self._elapsed

    def _state_at(self, step):
        """``(nominal, P)`` at history ``step`` with the corrections transported since."""
        P = step.anchor.P if step.elapsed == 0.0 else \
            self._propagated(step.anchor, step.elapsed, step.imu)[0]
        carried = [(self._transition_between(r.anchor, r.elapsed, r.imu, step.anchor,
                                             step.elapsed, step.imu), r)
                   for r in self._transported if r.t <= step.t < r.t_applied]
        carried = [(M, r) for M, r in carried if M is not None]
        if not carried:
            return step.nominal, P
        return eskf.inject(step.nominal, sum(M @ r.dx for M, r in carried)), \
            P - sum(M @ r.dP @ M.T for M, r in carried)

    def _transition(self, step):
        """Error-state transition from history ``step`` to the present, or None."""
        return self._transition_between(step.anchor, step.elapsed, step.imu, self._anchor,
                                        self._elapsed, self._imu_now, now=True)

    def _transition_between(self, a, elapsed_a, imu_a, b, elapsed_b, imu_b, now=False):
        """M from ``elapsed_a`` after anchor ``a`` to ``elapsed_b`` after anchor ``b``.

        Φ over each span between anchors (the one the covariance used, a part of one computed
        with the anchor's F), ``I - K H`` at each update. None when the chain is cut before
        ``a`` is reached.
        """
        if a is b:
            return self._span(a, elapsed_b - elapsed_a, imu_b)
        M = self._covariance()[1] if now else None  # the span the covariance used
        if M is None:
            M = self._span(b, elapsed_b, imu_b)
        anchor = b
        while True:
            previous = anchor.previous
            if previous is None:
                return None
            if anchor.gain is not None:
                K, H = anchor.gain
                M = M - (M @ K) @ H
            if previous is a:
                return M @ self._span(a, anchor.span - elapsed_a, imu_a)
            if anchor.Phi is not None:
                M = M @ anchor.Phi
            anchor = previous

    def _span(self, anchor, elapsed, imu_raw):
        """Φ over ``elapsed`` s after ``anchor`` (the identity for none)."""
        if elapsed <= 0.0 or imu_raw is None:
            return np.eye(L.size)
        F, Qc = self._process(anchor, imu_raw)
        return eskf.discretize(F, Qc, elapsed)[0]

    def _rerun(self, index, nominal, P, measurement):
        """Re-run the history from step ``index``, whose state is ``nominal, P``.

        The judged ``measurement`` is applied there, and every measurement of the steps after
        it again.
        """
        step = self.history[index]
        self.nominal, self._imu_now = nominal, step.imu
        self._set_P(P, link=False)
        # The corrections of later steps are applied again; those of earlier ones are in the
        # state at ``index`` and after.
        kept = [r for r in self._transported if r.t < step.t]
        for r in kept:
            r.t_applied = min(r.t_applied, step.t)
        self._transported = deque(kept)
        self._apply(measurement, count=False, step=step)
        self._keep(step)
        self._run_on(index, (), keep=True)
