"""Navigation error against a reference: the numbers behind ``evaluate`` and the tests.

The estimate is ``nav/fix`` (geodetic, with its NED covariance); the reference is
``sim/ground_truth_fix`` of a simulated bag, interpolated to the estimate's stamps: by default
the bag ``run`` read (its output names it; ``truth_of``). No map origin has to be shared:
both are geodetic, and errors are NED metres at the truth.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import msg_adapters as ad
from model_aided_nav.core import chi_square, earth, frames
from model_aided_nav.io import topics
from model_aided_nav.io.bagio import BagReader


@dataclass
class Track:
    """Errors along a run: stamps (s), NED error (m, estimate minus truth), NED σ (m).

    ``truth_ned``: the truth position (NED m from the first truth point), for distances and
    trajectory plots; ``cov_ne``: the horizontal covariance (N, 2, 2), for the NEES.
    """

    t: np.ndarray
    error_ned: np.ndarray
    sigma_ned: np.ndarray
    truth_ned: np.ndarray = None
    cov_ne: np.ndarray = None

    @property
    def horizontal(self):
        """Horizontal error, m."""
        return np.hypot(self.error_ned[:, 0], self.error_ned[:, 1])

    def window(self, start, end):
        """Return the part of the track with ``start <= t < end``."""
        keep = (self.t >= start) & (self.t < end)
        return Track(self.t[keep], self.error_ned[keep], self.sigma_ned[keep],
                     *(None if x is None else x[keep] for x in (self.truth_ned, self.cov_ne)))

    def _usable(self):
        """Stamps with a positive definite horizontal covariance (None without any)."""
        if self.cov_ne is None:
            return None
        P = self.cov_ne
        usable = np.all(np.isfinite(P), axis=(1, 2)) & (P[:, 0, 0] > 0.0) & (
            np.linalg.det(np.where(np.isfinite(P), P, 0.0)) > 0.0)
        return usable if usable.any() else None

    def horizontal_nees(self):
        """``e_NEᵀ P_NE⁻¹ e_NE`` per stamp: χ²(2) for a consistent filter.

        NaN where the estimate gave no positive definite covariance; None where it gave none.
        """
        usable = self._usable()
        if usable is None:
            return None
        nees = np.full(len(self.t), np.nan)
        e = self.error_ned[usable, :2]
        nees[usable] = np.einsum('ki,kij,kj->k', e, np.linalg.inv(self.cov_ne[usable]), e)
        return nees

    def nees_spread(self):
        """``(ν, lo, hi)``: how far from 1 a consistent filter's NEES per dof strays here.

        The stamps of a window are not independent draws: a position error lasts as long as
        its cause (a current or a heading error). For a consistent filter the error whitened
        by its own covariance, ``z = L⁻¹ e`` with ``P = L Lᵀ``, is a unit Gaussian process,
        and the mean of ``z_j²`` over a window of length T has the variance ``2 ∫ρ_j² / T``
        (``ρ_j`` the autocorrelation of ``z_j``, over all lags): that of ``χ²_ν / ν`` with
        ``ν = Σ_j T / ∫ρ_j²``, the effective degrees of freedom. ``lo``, ``hi``: the 95 %
        interval of ``χ²_ν / ν``. ``ρ`` is estimated from the run's own ``z`` (the biased
        estimate, summed to its first zero), which makes ``ν`` too large when the error
        lasts as long as the window: on simulated Gauss-Markov errors 93-95 % of the windows
        fall inside the interval for a correlation time up to a ninth of the window, 90 % at a
        third, 80 % at 1.7 windows. None without a covariance or with fewer than 3 stamps.
        """
        usable = self._usable()
        if usable is None or usable.sum() < 3:
            return None
        L = np.linalg.cholesky(self.cov_ne[usable])
        z = np.linalg.solve(L, self.error_ned[usable, :2, None])[..., 0]
        n = len(z)
        dt = float(np.median(np.diff(self.t[usable])))
        nu = 0.0
        for x in z.T:
            spectrum = np.fft.rfft(x, 2 * n)  # zero-padded: the linear autocorrelation
            ac = np.fft.irfft(spectrum * np.conj(spectrum), 2 * n)[:n]
            if not ac[0] > 0.0:
                return None
            rho = ac / ac[0]
            first_zero = int(np.argmax(rho < 0.0)) or n
            integral = dt * (2.0 * np.sum(rho[:first_zero] ** 2) - 1.0)
            nu += n * dt / max(integral, dt)
        return nu, chi_square.quantile(0.025, nu) / nu, chi_square.quantile(0.975, nu) / nu


def source_of(bag):
    """Return the input bag ``run`` recorded in an open output ``BagReader``, or None."""
    text = bag.custom_data.get('model_aided_nav.source_bag')
    return Path(text) if text else None


def truth_of(estimate_bag, truth_bag=None):
    """Return the bag to read the simulator's truth from.

    ``truth_bag`` if given, else ``estimate_bag`` if it holds the truth (a simulated bag,
    another tool's output), else the input bag ``run`` recorded as its source: ``run`` does
    not copy the truth into its output. ValueError when none of them is there.
    """
    if truth_bag is not None:
        return truth_bag
    with BagReader(estimate_bag) as bag:
        if topics.resolve('sim/ground_truth_fix') in bag.topics:
            return estimate_bag
        source = source_of(bag)
    if source is None or not source.exists():
        raise ValueError(f'{estimate_bag}: no sim/ground_truth_fix in it, and its source bag '
                         f'{source or "(not recorded)"} is not there: give the truth bag')
    return source


def read_fixes(path, topic):
    """Stamps (s), (lat, lon, h) and NED covariances (N, 3, 3; NaN if none) of a NavSatFix.

    Read as bytes and decoded together (``msg_adapters.fixes_from_cdr``).
    """
    msgtype = 'sensor_msgs/msg/NavSatFix'
    with BagReader(path) as bag:
        records = list(bag.records({topic: msgtype}, raw=[topic]))
        t, lat, lon, h, cov = ad.fixes_from_cdr(
            [r.msg for r in records],
            lambda i: bag.deserialize(topic, msgtype, records[i].msg, records[i].t_recv_ns))
    return t, np.column_stack((lat, lon, h)), cov


def track(estimate_bag, truth_bag=None):
    """``Track`` of ``nav/fix`` in ``estimate_bag`` against the truth (``truth_of``)."""
    return _track(estimate_bag, truth_bag)[0]


def truth_translation(estimate_bag):
    """Return the truth's point (base_link FLU, m) as the run recorded it; zeros if none."""
    with BagReader(estimate_bag) as bag:
        text = bag.custom_data.get('model_aided_nav.truth_translation_m')
    return np.array([float(v) for v in text.split(',')]) if text else np.zeros(3)


def _track(estimate_bag, truth_bag):
    """``Track`` and the estimate's full NED covariances at its stamps.

    ``nav/fix`` is base_link's position; a truth of another point (``truth_translation``) is
    moved to base_link with its own attitude first.
    """
    truth_bag = truth_of(estimate_bag, truth_bag)
    t, est, cov = read_fixes(estimate_bag, 'nav/fix')
    t_ref, ref, _ = read_fixes(truth_bag, 'sim/ground_truth_fix')
    if len(t) == 0 or len(t_ref) < 2:
        raise ValueError(f'{estimate_bag}: needs nav/fix, and sim/ground_truth_fix in '
                         f'{truth_bag}')
    keep = (t >= t_ref[0]) & (t <= t_ref[-1])
    t, est, cov = t[keep], est[keep], cov[keep]
    truth = interpolated(t, t_ref, ref)
    datum = earth.Datum(float(truth[0, 0]), float(truth[0, 1]), 0.0)
    truth_ned = earth.geodetic_to_ned(truth[:, 0], truth[:, 1], truth[:, 2], datum)
    offset = truth_translation(estimate_bag)
    if offset.any():
        t_q, _, q, _ = odometry(truth_bag, 'sim/ground_truth')
        R_n_b = frames.quat_to_rotmat(q[np.clip(np.searchsorted(t_q, t), 0, len(t_q) - 1)])
        truth_ned = truth_ned - R_n_b @ (frames.R_FLU_FRD @ offset)
    error = earth.geodetic_to_ned(est[:, 0], est[:, 1], est[:, 2], datum) - truth_ned
    return Track(t, error, np.sqrt(np.diagonal(cov, axis1=1, axis2=2)), truth_ned,
                 cov[:, :2, :2]), cov


def odometry(path, topic):
    """Stamps (s), NED velocity, ``q_n_b`` and velocity covariance of an Odometry topic."""
    t, v, q, P = [], [], [], []
    with BagReader(path) as bag:
        for record in bag.records({topic: 'nav_msgs/msg/Odometry'}):
            nav = ad.nav_solution_from_odometry(record.msg, covariances=('velocity',))
            t.append(nav.t)
            v.append(nav.v_eb_n)
            q.append(nav.q_n_b)
            P.append(nav.P_v_n)
    return np.array(t), np.array(v), np.array(q), np.array(P)


def interpolated(t, t_ref, x):
    """``x`` (N, k), sampled at ``t_ref``, interpolated column by column at ``t``."""
    return np.column_stack([np.interp(t, t_ref, x[:, i]) for i in range(x.shape[1])])


@dataclass
class Consistency:
    """Normalized estimation error squared along a run (3-D position and NED velocity).

    ``nees_position[k] = e_kᵀ P_k⁻¹ e_k`` is χ²(3) for a consistent filter; ``inside_1sigma``
    says whether the horizontal error is within the horizontal 1σ bound
    ``sqrt(σ_N² + σ_E²)`` (63 % of the time for a consistent, circular error).
    """

    t: np.ndarray
    nees_position: np.ndarray
    nees_velocity: np.ndarray
    inside_1sigma: np.ndarray


def consistency(estimate_bag, truth_bag=None):
    """``Consistency`` of ``nav/fix`` and ``nav/odometry`` against the simulator's truth."""
    truth_bag = truth_of(estimate_bag, truth_bag)
    errors, P = _track(estimate_bag, truth_bag)
    e = errors.error_ned
    nees_p = np.einsum('ki,kij,kj->k', e, np.linalg.inv(P), e)
    t_v, v, _, P_v = odometry(estimate_bag, 'nav/odometry')
    t_ref, v_ref, _, _ = odometry(truth_bag, 'sim/ground_truth')
    index = np.searchsorted(t_v, errors.t)
    index = np.clip(index, 0, len(t_v) - 1)
    v, P_v = v[index], P_v[index]
    truth_v = interpolated(errors.t, t_ref, v_ref)
    dv = v - truth_v
    nees_v = np.einsum('ki,kij,kj->k', dv, np.linalg.inv(P_v), dv)
    sigma_h = np.sqrt(P[:, 0, 0] + P[:, 1, 1])
    return Consistency(errors.t, nees_p, nees_v, errors.horizontal <= sigma_h)


# -- the evaluate report ------------------------------------------------------------------


def summary(track):
    """Error figures of a (part of a) ``Track``: max/RMS/final error, distance, 1σ/2σ share.

    ``within_Nsigma`` is the share of stamps whose horizontal error is inside N times the
    horizontal bound ``sqrt(σ_N² + σ_E²)``. ``nees_per_dof`` is the mean horizontal NEES
    over 2 (1 for a consistent filter), ``within_1sigma_ellipse`` the share inside the 2-D
    1σ ellipse (39 % for a consistent filter), ``nees_dof`` its effective degrees of freedom
    and ``nees_per_dof_95`` the interval a consistent filter's would fall in
    (``Track.nees_spread``).
    """
    h = track.horizontal
    if len(h) == 0:
        return {'max_m': None, 'rms_m': None, 'final_m': None, 'distance_m': 0.0,
                'within_1sigma': None, 'within_2sigma': None, 'nees_per_dof': None,
                'within_1sigma_ellipse': None, 'nees_dof': None, 'nees_per_dof_95': None,
                'n': 0}
    nees = track.horizontal_nees()
    spread = track.nees_spread()
    bound = np.hypot(track.sigma_ned[:, 0], track.sigma_ned[:, 1])
    steps = np.diff(track.truth_ned[:, :2], axis=0) if track.truth_ned is not None else []
    return {'max_m': float(h.max()), 'rms_m': float(np.sqrt(np.mean(h ** 2))),
            'final_m': float(h[-1]),
            'distance_m': float(np.linalg.norm(steps, axis=1).sum()) if len(steps) else 0.0,
            'within_1sigma': float(np.mean(h <= bound)),
            'within_2sigma': float(np.mean(h <= 2.0 * bound)),
            'nees_per_dof': None if nees is None else float(np.nanmean(nees) / 2.0),
            'within_1sigma_ellipse': None if nees is None else float(
                np.mean(nees[np.isfinite(nees)] <= 1.0)),
            'nees_dof': None if spread is None else float(spread[0]),
            'nees_per_dof_95': None if spread is None else [float(x) for x in spread[1:]],
            'n': int(len(h))}


WORLD_TWISTS = ('sim/current', 'nav/current')  # map frame (ENU); the others are body (FLU)


def read_twists(bag, topic):
    """Read a TwistStamped or TwistWithCovarianceStamped topic of an open ``BagReader``.

    Returns stamps (s) and velocities (N, 3): NED for map-frame topics, FRD for body ones.
    """
    kind = topics.CONTRACT[topic]
    read = ad.velocity_from_twist_stamped if kind.endswith('/TwistStamped') else \
        ad.velocity_from_twist
    frame, axes = ('enu', 'world') if topic in WORLD_TWISTS else ('flu', 'body')
    t, v = [], []
    for record in bag.records({topic: kind}):
        sample = read(record.msg, frame, axes)
        t.append(sample.t)
        v.append(sample.v)
    return np.array(t), np.array(v).reshape(-1, 3)


def read_currents(path, topic):
    """Stamps (s) and NED current (N, 3) of ``nav/current`` or ``sim/current`` (none: empty)."""
    with BagReader(path) as bag:
        if topics.resolve(topic) not in bag.topics:
            return np.zeros(0), np.zeros((0, 3))
        return read_twists(bag, topic)


def current_errors(estimate_bag, truth_bag=None):
    """Stamps, estimated and true NED current at the estimate's stamps.

    None without truth, and for a run that did not estimate the current: one whose
    ``nav/current`` never left its first value (without water-relative aiding the current
    states are not observed, and the filter publishes its prior).
    """
    t, c = read_currents(estimate_bag, 'nav/current')
    t_ref, c_ref = read_currents(truth_of(estimate_bag, truth_bag), 'sim/current')
    if len(t) == 0 or len(t_ref) < 2 or not np.any(c[:, :2] != c[0, :2]):
        return None
    keep = (t >= t_ref[0]) & (t <= t_ref[-1])
    t, c = t[keep], c[keep]
    return t, c, interpolated(t, t_ref, c_ref)


def direction_deg(c_ned):
    """Return the current direction of eq. 19, ``atan2(east, north)`` in [0, 360) degrees."""
    return np.degrees(np.arctan2(c_ned[..., 1], c_ned[..., 0])) % 360.0


def windows(bag_path, extra=()):
    """{name: (t0, t1) absolute s}: the run's outages, the scenario's USBL outages, ``extra``.

    Outage times in the output bag are seconds from the input bag's start (recorded by
    ``run``); ``extra`` holds (name, t0, t1) in the same convention.
    """
    from model_aided_nav.sim.scenario import load_scenario  # only for simulated bags
    with BagReader(bag_path) as bag:
        custom = bag.custom_data
        start = int(custom.get('model_aided_nav.start_ns', bag.start_ns)) * 1e-9
    spans = []
    for item in filter(None, custom.get('model_aided_nav.outages', '').split(';')):
        sensor, t0, t1 = item.split(':')
        spans.append((f'{sensor}_outage', float(t0), float(t1)))
    name = custom.get('model_aided_nav.scenario')
    if name:
        try:
            usbl = load_scenario(name).sensors.usbl
            spans += [('usbl_outage', float(a), float(b)) for a, b in usbl.outages_s]
        except Exception:  # noqa: B902 - a renamed or foreign scenario: no windows from it
            pass
    spans += list(extra)
    out = {}
    for label, t0, t1 in spans:
        key, k = label, 2
        while key in out:
            key, k = f'{label}_{k}', k + 1
        out[key] = (start + t0, start + t1)
    return out


def report(estimate_bag, truth_bag=None, extra_windows=()):
    """Return the ``evaluate --json`` mapping of one output bag (the error figures and more)."""
    truth_bag = truth_of(estimate_bag, truth_bag)
    errors = track(estimate_bag, truth_bag)
    with BagReader(estimate_bag) as bag:
        custom = bag.custom_data
    out = {'bag': str(estimate_bag), 'aiding': custom.get('model_aided_nav.aiding'),
           'overall': summary(errors), 'windows': {},
           'seeded_from_truth': custom.get('model_aided_nav.seeded_from_truth') == 'true'}
    current = current_errors(estimate_bag, truth_bag)
    rms = None
    if current is not None:
        t_c, c, c_true = current
        err = np.linalg.norm((c - c_true)[:, :2], axis=1)
        rms = float(np.sqrt(np.mean(err ** 2)))
    out['current'] = {'rms_error_m_s': rms}
    for name, (t0, t1) in windows(estimate_bag, extra_windows).items():
        part = summary(errors.window(t0, t1))
        if not part['n']:
            continue  # outside this run (a scenario outage after a shortened mission)
        # s from the run's first fused position; an open-ended outage ends with the run
        part['start_s'] = max(t0, errors.t[0]) - errors.t[0]
        part['end_s'] = min(t1, errors.t[-1]) - errors.t[0]
        if current is not None:
            before = (t_c >= t0 - 600.0) & (t_c < t0)  # the 10 min before the window
            if before.any():
                mag, mag_true = (np.linalg.norm(x[before][-1, :2]) for x in (c, c_true))
                dirs = direction_deg(np.array([c[before][-1], c_true[before][-1]]))
                part['current_before'] = {
                    'error_m_s': float(np.linalg.norm((c - c_true)[before][-1, :2])),
                    'magnitude_m_s': float(mag), 'true_magnitude_m_s': float(mag_true),
                    'direction_error_deg': float((dirs[0] - dirs[1] + 180.0) % 360.0 - 180.0)}
        out['windows'][name] = part
    return out
