"""Every F block and every H against finite differences of the nonlinear model."""

from dataclasses import replace
import math

import numpy as np
import pytest
from scipy.linalg import expm

from model_aided_nav.core import aiding, earth, eskf, frames, strapdown
from model_aided_nav.core.types import DepthSample, FixSample, OrientationSample, \
    VelocitySample

L = eskf.LAYOUT
RNG = np.random.default_rng(11)
NOISE = eskf.ProcessNoise(
    accel_vrw=1e-4, gyro_arw=1e-6, gyro_bias_sigma=1e-7, gyro_bias_tau_s=3600.0,
    accel_bias_sigma=1e-4, accel_bias_tau_s=1800.0, model_sigma=(0.05, 0.05, 0.05),
    model_tau_s=(600.0, 600.0, 300.0), current_sigma=(0.1, 0.1, 0.01),
    current_tau_s=(7200.0, 7200.0, 7200.0), current_rate_sigma=3e-5, current_rate_tau_s=3600.0,
    current_rate_turn=1e-4, transient_sigma=(0.01, 0.005, 0.02),
    transient_tau_s=(60.0, 45.0, 300.0))
OMEGA = np.array([0.01, -0.02, 0.15])   # rad/s, a turning vehicle
F_MEAS = np.array([0.3, 0.5, -9.7])     # m/s²


def nominal():
    nav = strapdown.NavState.from_arrays(
        math.radians(59.4), math.radians(10.5), -35.0, [1.4, -0.6, 0.1],
        frames.euler_to_quat(0.08, -0.05, 2.2))
    return eskf.Nominal(nav, np.array([2e-6, -1e-6, 3e-6]), np.array([1e-3, -2e-3, 5e-4]),
                        np.array([0.02, -0.01, 0.03]), np.array([0.05, -0.03, 0.002]),
                        np.array([0.003, 0.002, -0.004, 0.001]), np.array([0.004]),
                        np.array([2e-5, -3e-5]), np.array([0.006, -0.002, 0.01]))


def error_between(true, est):
    """Error-state coordinates of ``true`` relative to ``est`` (the inverse of inject)."""
    R_N, R_E = earth.radii_of_curvature(est.nav.lat)
    dx = np.zeros(L.size)
    dx[L.p] = [(true.nav.lat - est.nav.lat) * (R_N + est.nav.h),
               (true.nav.lon - est.nav.lon) * (R_E + est.nav.h) * math.cos(est.nav.lat),
               -(true.nav.h - est.nav.h)]
    dx[L.v] = true.nav.v_eb_n - est.nav.v_eb_n
    dx[L.att] = frames.quat_to_rotvec(frames.quat_multiply(
        true.nav.q_n_b, frames.quat_conjugate(est.nav.q_n_b)))
    for block, a, b in ((L.bg, true.b_g, est.b_g), (L.ba, true.b_a, est.b_a),
                        (L.m, true.m, est.m), (L.c, true.c, est.c), (L.dvl, true.dvl, est.dvl),
                        (L.hb, true.hb, est.hb), (L.cr, true.cr, est.cr),
                        (L.mt, true.mt, est.mt)):
        dx[block] = a - b
    return dx


def propagate(state, dt):
    """Propagate the nonlinear model: strapdown with this state's biases.

    Markov means decay; the current follows its trend, which turns (exactly: with the
    horizontal vectors as complex numbers north + i east, ``ż = -a z + r``, ``ṙ = (iΩ - b) r``).
    """
    sample = tuple(OMEGA - state.b_g) + tuple(F_MEAS - state.b_a)
    nav = strapdown.step(state.nav, sample, sample, sample, dt)
    decay = np.exp(-dt / np.array(NOISE.model_tau_s)), np.exp(-dt / np.array(
        NOISE.current_tau_s))
    a = 1.0 / NOISE.current_tau_s[0]
    k = 1j * NOISE.current_rate_turn - 1.0 / NOISE.current_rate_tau_s
    r = complex(*state.cr)
    turned = r * np.exp(k * dt)
    trend = np.array([turned.real, turned.imag])
    current = state.c * decay[1]
    moved = r * (np.exp(k * dt) - math.exp(-a * dt)) / (a + k)
    current[:2] += [moved.real, moved.imag]
    return eskf.Nominal(nav, state.b_g * math.exp(-dt / NOISE.gyro_bias_tau_s),
                        state.b_a * math.exp(-dt / NOISE.accel_bias_tau_s),
                        state.m * decay[0], current, state.dvl, state.hb, trend,
                        state.mt * np.exp(-dt / np.array(NOISE.transient_tau_s)))


# Perturbation sizes per error block: big enough that float latitude (about 1e-9 m) is noise
# far below the smallest entries (v/R ~ 1e-7 1/s), small enough to stay linear.
SCALES = np.r_[[100.0] * 3, [1e-2] * 3, [1e-3] * 3, [1e-6] * 3, [1e-3] * 3, [1e-2] * 6,
               [1e-3] * 4, [1e-3], [1e-4] * 2, [1e-2] * 3]
# Float resolution of each error component (position: a float latitude on the ground;
# velocity: eps times a few m/s; attitude: eps of a unit quaternion), with margin.
RESOLUTION = np.r_[[2e-9] * 3, [1e-15] * 3, [4e-16] * 3, [1e-21] * 3, [1e-18] * 3, [1e-17] * 6,
                   [1e-18] * 4, [1e-18], [1e-20] * 2, [1e-17] * 3]


def transition_fd(est, dt):
    """Φ(dt) of the nonlinear model by central differences in the error state."""
    base = propagate(est, dt)
    Phi = np.zeros((L.size, L.size))
    for i in range(L.size):
        dx = np.zeros(L.size)
        dx[i] = SCALES[i]
        plus = error_between(propagate(eskf.inject(est, dx), dt), base)
        minus = error_between(propagate(eskf.inject(est, -dx), dt), base)
        Phi[:, i] = (plus - minus) / (2 * SCALES[i])
    return Phi


def test_process_model_matches_finite_differences():
    """Compare F with (Φ(+dt) - Φ(-dt)) / 2dt of the nonlinear model.

    Central in time too, so the discretization's second-order terms cancel and F itself is
    compared.
    """
    est = nominal()
    # Short enough that the O(dt²) residual of the central difference (the body turns within
    # the step) is below 0.1 %; the explicit floor covers the float noise this costs.
    dt = 1e-3
    F, Qc = eskf.process_model(est, F_MEAS - est.b_a, NOISE)
    F_fd = (transition_fd(est, dt) - transition_fd(est, -dt)) / (2 * dt)
    # What the differences resolve, entry by entry.
    floor = RESOLUTION[:, None] / (4 * SCALES[None, :] * dt)
    # 0.1 % of each block, that floor, and 5e-9 1/s (the v/R terms change within the step
    # with the nominal velocity; 5e-9 1/s is 2e-5 over an hour).
    for rname, rows in L.slices.items():
        for cname, cols in L.slices.items():
            block, fd = F[rows, cols], F_fd[rows, cols]
            scale = max(np.abs(fd).max(), np.abs(block).max())
            tolerance = 1e-3 * scale + 5e-9 + floor[rows, cols]
            assert np.all(np.abs(block - fd) <= tolerance), \
                f'F[{rname}, {cname}]:\n{block}\nfinite differences:\n{fd}'

    assert np.all(np.diag(Qc) >= 0.0)


def test_process_model_keeps_a_state_but_not_its_force():
    """F of one state asked again with another force is that of a fresh model, to the bit."""
    est, other = nominal(), nominal()._replace(nav=strapdown.step(
        nominal().nav, *([(0.01, 0.0, 0.02, 0.1, 0.0, -9.8)] * 3), 0.01))
    model = eskf.ProcessModel(NOISE)
    for state, force in ((est, F_MEAS), (est, F_MEAS * 1.5), (other, F_MEAS), (est, -F_MEAS)):
        np.testing.assert_array_equal(model.F(state, force),
                                      eskf.process_model(state, force, NOISE)[0])
    F = model.F(est, F_MEAS)
    F[0, 0] = 1.0  # a caller's own copy: the next F does not see it
    assert model.F(est, F_MEAS)[0, 0] != 1.0


def test_a_current_trend_without_its_sigma_is_left_out():
    """With no σ the trend is coupled to nothing and nothing drives it.

    The other states then propagate as in a filter without it.
    """
    est = nominal()
    F, Qc = eskf.process_model(est, F_MEAS - est.b_a, replace(NOISE, current_rate_sigma=0.0))
    assert not F[L.cr, :].any() and not F[:, L.cr].any() and not Qc[L.cr, L.cr].any()
    F_on, _ = eskf.process_model(est, F_MEAS - est.b_a, NOISE)
    np.testing.assert_array_equal(F_on[L.c, L.cr], [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])


def test_discrete_transition_is_the_matrix_exponential():
    est = nominal()
    F, Qc = eskf.process_model(est, F_MEAS - est.b_a, NOISE)
    for dt in (0.01, 0.1):
        Phi, Qd = eskf.discretize(F, Qc, dt)
        # Second order: the error is bounded by the third-order remainder.
        a = np.linalg.norm(F * dt, np.inf)
        bound = a ** 3 / 6 * np.exp(a)
        assert np.abs(Phi - expm(F * dt)).max() <= bound
        assert np.linalg.eigvalsh(Qd).min() >= -1e-30
    # ...and the bound is tight enough to tell a first-order transition apart.
    a = np.linalg.norm(F * 0.01, np.inf)
    assert np.abs(np.eye(L.size) + F * 0.01 - expm(F * 0.01)).max() > a ** 3 / 6 * np.exp(a)


def measurement_jacobian_fd(make):
    est = nominal()
    base = make(est)
    H_fd = np.zeros_like(base.H)
    for i in range(L.size):
        dx = np.zeros(L.size)
        dx[i] = SCALES[i] * 1e-2
        plus, minus = make(eskf.inject(est, dx)), make(eskf.inject(est, -dx))
        H_fd[:, i] = -(plus.y - minus.y) / (2 * dx[i])
    return base.H, H_fd


@pytest.mark.parametrize('name, make', [
    ('dvl', lambda x: aiding.dvl(x, VelocitySample(t=0.0, v=np.array([1.5, -0.4, 0.2])),
                                 OMEGA - x.b_g, frames.euler_to_rotmat(0.01, 0.0, 0.02),
                                 np.array([-0.3, 0.05, 0.1]), aiding.Noise(0.01))),
    ('model', lambda x: aiding.water_velocity(
        x, VelocitySample(t=0.0, v=np.array([1.4, 0.05, 0.0])), aiding.Noise((0.02, 0.02, 0.05)))),
    ('model, its manoeuvre error a state', lambda x: aiding.water_velocity(
        x, VelocitySample(t=0.0, v=np.array([1.4, 0.05, 0.0])), aiding.Noise((0.02, 0.02, 0.05)),
        transient=True)),
    ('depth', lambda x: aiding.depth(x, DepthSample(t=0.0, depth=35.2), np.array(
        [0.2, 0.0, -0.1]), aiding.Noise(0.02))),
    ('lake depth', lambda x: aiding.depth(x, DepthSample(t=0.0, depth=35.2), np.array(
        [0.2, 0.0, -0.1]), aiding.Noise(0.02), surface_h=120.0)),
    # A fix near the nominal: H is the Jacobian at zero innovation (curvature terms scale
    # with the innovation).
    ('fix', lambda x: aiding.position(x, FixSample(t=0.0, lat=math.radians(59.4) + 1e-9,
                                                   lon=math.radians(10.5) - 1e-9, h=-35.1),
                                      np.array([0.3, 0.1, -0.2]), aiding.Noise(1.0))),
    ('heading', lambda x: aiding.heading(x, OrientationSample(
        t=0.0, q_n_b=frames.euler_to_quat(0.0, 0.0, 2.21)), aiding.Noise(0.01))),
])
def test_measurement_jacobians_match_finite_differences(name, make):
    H, H_fd = measurement_jacobian_fd(make)
    np.testing.assert_allclose(H, H_fd, atol=1e-6 * max(1.0, np.abs(H_fd).max()),
                               err_msg=name)


def test_unusable_samples_give_none():
    est = nominal()
    nan = VelocitySample(t=0.0, v=np.full(3, np.nan))
    assert aiding.dvl(est, nan, OMEGA, np.eye(3), np.zeros(3), aiding.Noise(0.01)) is None
    assert aiding.water_velocity(est, nan, aiding.Noise(0.02)) is None
    assert aiding.position(est, FixSample(t=0.0, lat=1.0, lon=0.0, h=0.0, has_fix=False),
                           np.zeros(3), aiding.Noise(1.0)) is None


@pytest.mark.parametrize('policy, variances', [
    ('message', [0.0001, 4e-6, 0.0]),
    ('config', [0.01, 0.01, 0.01]),
    ('max', [0.0001, 2.5e-5, 2.5e-5]),
])
def test_noise_policies(policy, variances):
    """message: the driver's; config: the configured σ; max: each axis at least the floor."""
    cov = np.array([[1e-4, 1e-5, 0.0], [1e-5, 4e-6, 0.0], [0.0, 0.0, 0.0]])
    noise = aiding.Noise(0.1, policy, floor=0.005)
    R = noise.R(cov)
    np.testing.assert_allclose(R.diagonal(), variances, rtol=1e-12)
    if policy != 'config':  # the message's correlation is kept
        assert R[0, 1] / np.sqrt(R[0, 0] * R[1, 1]) == pytest.approx(0.5)
    np.testing.assert_allclose(R, R.T)
    assert np.linalg.eigvalsh(R).min() >= 0.0
    # Without a covariance every policy takes the configured σ.
    np.testing.assert_allclose(noise.R(None), np.eye(3) * 0.01)
    np.testing.assert_allclose(noise.R(None, 1), [[0.01]])


def test_joseph_correction_matches_the_textbook_form_and_stays_pd():
    A = RNG.normal(size=(L.size, L.size))
    P = A @ A.T + np.eye(L.size)
    H = RNG.normal(size=(3, L.size))
    R = np.diag([0.1, 0.2, 0.3])
    y = RNG.normal(size=3)
    update = eskf.correct(P, y, H, R)
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    np.testing.assert_allclose(update.dx, K @ y, rtol=1e-10)
    np.testing.assert_allclose(update.P, (np.eye(L.size) - K @ H) @ P, rtol=1e-8, atol=1e-10)
    S_gated, nis = eskf.innovation(P, y, H, R)
    np.testing.assert_allclose(S_gated, S, rtol=1e-12)
    assert nis == pytest.approx(y @ np.linalg.solve(S, y))
    for _ in range(200):  # many very precise measurements: Joseph form keeps P PD
        update = eskf.correct(update.P, np.zeros(3), H, R * 1e-6)
    np.testing.assert_allclose(update.P, update.P.T, atol=0.0)
    assert np.linalg.eigvalsh(update.P).min() > 0.0


def test_inject_then_error_between_round_trips():
    est = nominal()
    dx = RNG.normal(size=L.size) * np.r_[[1.0] * 3, [0.1] * 3, [1e-3] * 3, [1e-6] * 3,
                                          [1e-3] * 3, [0.01] * 6, [1e-3] * 4, [1e-3],
                                          [1e-5] * 2, [0.01] * 3]
    np.testing.assert_allclose(error_between(eskf.inject(est, dx), est), dx, rtol=1e-6,
                               atol=1e-12)


def test_depth_is_below_the_water_surface():
    """A lake 120 m above the ellipsoid: 8 m deep is at h = 112 m."""
    est = nominal()
    nav = est.nav._replace(h=112.0)
    est = est._replace(nav=nav)
    m = aiding.depth(est, DepthSample(t=0.0, depth=8.0), np.zeros(3), aiding.Noise(0.02),
                     surface_h=120.0)
    assert abs(m.y[0]) < 1e-9
