from dataclasses import replace

import numpy as np
import pytest

import msg_adapters as ad
from model_aided_nav.core import frames
from model_aided_nav.core.types import ActuatorSample, DepthSample, FixSample, HealthStatus, \
    ImuSample, NavSolution, VelocitySample
from msg_adapters import cdr
from msg_adapters.common import not_provided

RNG = np.random.default_rng(42)


def random_spd(n):
    a = RNG.normal(size=(n, n))
    return a @ a.T + n * np.eye(n)


def level_of(status):
    """Diagnostic level as an int for either library (rclpy holds bytes)."""
    return status.level[0] if isinstance(status.level, bytes) else int(status.level)


def raw_imu(kit, omega, f, cov_omega=None, cov_f=None, q=(0.0, 0.0, 0.0, 1.0), cov_q=None):
    zeros = np.zeros(9)
    return kit.new(
        'sensor_msgs/msg/Imu', header=kit.header(1_500_000_000, 'imu_link'),
        orientation=kit.quaternion(q),
        orientation_covariance=not_provided(3) if cov_q is None else np.asarray(cov_q, float),
        angular_velocity=kit.vector3(omega),
        angular_velocity_covariance=zeros if cov_omega is None else np.ravel(cov_omega),
        linear_acceleration=kit.vector3(f),
        linear_acceleration_covariance=zeros if cov_f is None else np.ravel(cov_f))


def serializes(kit, msg):
    """Check that the message is well-formed for its library: it serializes."""
    if type(msg).__module__.startswith('rosbags'):
        from model_aided_nav.io.bagio import jazzy_typestore
        return len(jazzy_typestore().serialize_cdr(msg, msg.__msgtype__)) > 0
    from rclpy.serialization import serialize_message
    return len(serialize_message(msg)) > 0


def test_imu_in_flu_at_rest_is_minus_g_in_frd(kit):
    sample = ad.imu_from_msg(raw_imu(kit, [0.0, 0.0, 0.0], [0.0, 0.0, 9.81]), 'flu')
    np.testing.assert_allclose(sample.f_ib_b, [0.0, 0.0, -9.81])
    assert sample.t == pytest.approx(1.5)
    assert sample.cov_omega is None and sample.cov_f is None


def test_imu_flu_axes_and_covariances_flip(kit):
    P = np.diag([1e-6, 2e-6, 3e-6])
    P[0, 1] = P[1, 0] = 5e-7
    sample = ad.imu_from_msg(raw_imu(kit, [0.1, 0.2, 0.3], [1.0, 2.0, 3.0], cov_omega=P), 'flu')
    np.testing.assert_allclose(sample.omega_ib_b, [0.1, -0.2, -0.3])
    np.testing.assert_allclose(sample.f_ib_b, [1.0, -2.0, -3.0])
    np.testing.assert_allclose(sample.cov_omega[0, 1], -5e-7)
    frd = ad.imu_from_msg(raw_imu(kit, [0.1, 0.2, 0.3], [1.0, 2.0, 3.0]), 'frd')
    np.testing.assert_allclose(frd.omega_ib_b, [0.1, 0.2, 0.3])


def test_imu_mounting_rotation(kit):
    # Sensor x points to the vehicle's starboard: R_b_s is a +90° yaw.
    R_b_s = frames.euler_to_rotmat(0.0, 0.0, np.pi / 2)
    sample = ad.imu_from_msg(raw_imu(kit, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0],
                                     cov_f=np.diag([1.0, 2.0, 3.0])), 'frd', R_b_s)
    np.testing.assert_allclose(sample.f_ib_b, [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(np.diag(sample.cov_f), [2.0, 1.0, 3.0], atol=1e-15)


@pytest.mark.parametrize('field', ['angular_velocity', 'linear_acceleration'])
def test_imu_non_finite_names_the_field(kit, field):
    bad = [0.0, float('nan'), 0.0]
    good = [0.0, 0.0, 0.0]
    msg = raw_imu(kit, bad if field == 'angular_velocity' else good,
                  bad if field == 'linear_acceleration' else good)
    with pytest.raises(ad.MessageError) as err:
        ad.imu_from_msg(msg)
    assert err.value.field == field


def test_imu_bad_covariance_is_rejected(kit):
    msg = raw_imu(kit, [0.0] * 3, [0.0] * 3, cov_f=np.diag([1.0, -1.0, 1.0]))
    with pytest.raises(ad.MessageError, match='linear_acceleration_covariance'):
        ad.imu_from_msg(msg)
    # A consumer that skips the covariances (the filter has its own IMU noise) takes it.
    sample = ad.imu_from_msg(msg, covariances=False)
    assert sample.cov_f is None and np.all(sample.f_ib_b == 0.0)


def test_imu_round_trip_and_serializes(kit):
    sample = ad.imu_from_msg(raw_imu(kit, [0.01, -0.02, 0.03], [0.1, 0.2, -9.8],
                                     cov_omega=random_spd(3)))
    msg = ad.imu_to_msg(kit, sample, 'imu_link', 'flu')
    assert serializes(kit, msg)
    assert msg.orientation_covariance[0] == -1.0
    back = ad.imu_from_msg(msg)
    np.testing.assert_allclose(back.omega_ib_b, sample.omega_ib_b, atol=1e-15)
    np.testing.assert_allclose(back.cov_omega, sample.cov_omega, atol=1e-15)


def test_compass_orientation_enu_to_ned(kit):
    # ENU yaw 0 faces east; in NED that is yaw +90°.
    q_enu = frames.euler_to_quat(0.0, 0.0, 0.0)
    msg = raw_imu(kit, [0.0] * 3, [0.0] * 3, q=q_enu, cov_q=np.diag([1e-4, 1e-4, 4e-4]).ravel())
    sample = ad.orientation_from_msg(msg, 'enu')
    roll, pitch, yaw = frames.quat_to_euler(sample.q_n_b)
    assert yaw == pytest.approx(np.pi / 2) and abs(roll) < 1e-12 and abs(pitch) < 1e-12
    np.testing.assert_allclose(np.diag(sample.cov_att_n), [1e-4, 1e-4, 4e-4])
    back = ad.orientation_from_msg(ad.orientation_to_msg(kit, sample, 'compass'), 'enu')
    np.testing.assert_allclose(back.q_n_b, sample.q_n_b, atol=1e-15)


def test_compass_without_orientation_is_rejected(kit):
    with pytest.raises(ad.MessageError, match='orientation not provided'):
        ad.orientation_from_msg(raw_imu(kit, [0.0] * 3, [0.0] * 3))


def make_nav(yaw=0.7):
    P_pose = random_spd(6) * 1e-2
    return NavSolution(t=12.25, p_n=np.array([10.0, 20.0, 5.0]),
                       v_eb_n=np.array([1.0, 0.2, -0.1]),
                       q_n_b=frames.euler_to_quat(0.05, -0.1, yaw),
                       omega_eb_b=np.array([0.01, 0.02, -0.03]), P_pose=P_pose,
                       P_v_n=random_spd(3) * 1e-3, P_omega_b=random_spd(3) * 1e-6)


@pytest.mark.parametrize('convention', ['enu', 'ned'])
def test_odometry_round_trips_within_1e12(kit, convention):
    nav = make_nav()
    msg = ad.nav_solution_to_odometry(kit, nav, convention)
    assert serializes(kit, msg)
    back = ad.nav_solution_from_odometry(msg, convention)
    for name in ('p_n', 'v_eb_n', 'q_n_b', 'omega_eb_b', 'P_pose', 'P_v_n', 'P_omega_b'):
        np.testing.assert_allclose(getattr(back, name), getattr(nav, name), rtol=0, atol=1e-12,
                                   err_msg=name)
    assert back.t == nav.t


@pytest.mark.parametrize('convention', ['enu', 'ned'])
def test_odometry_reader_float_path_gives_the_bits_of_the_array_products(kit, convention):
    """The flips and the quaternion in floats, against the array code they replaced."""
    conv = ad.get_convention(convention)
    Rw, Rb = conv.R_world, conv.R_body
    rng = np.random.default_rng(3)
    for _ in range(200):
        nav = replace(make_nav(), p_n=rng.normal(size=3) * 1e3, v_eb_n=rng.normal(size=3),
                      omega_eb_b=rng.normal(size=3) * 0.1)
        msg = ad.nav_solution_to_odometry(kit, nav, convention)
        o, p = msg.pose.pose.orientation, msg.pose.pose.position
        v, w = msg.twist.twist.linear, msg.twist.twist.angular
        q = rng.normal(size=4)  # within the reader's tolerance of a unit quaternion
        o.x, o.y, o.z, o.w = (q / np.linalg.norm(q) * (1.0 + rng.uniform(-5e-4, 5e-4))).tolist()
        back = ad.nav_solution_from_odometry(msg, convention)
        q = np.array([o.x, o.y, o.z, o.w])
        R_n_b = Rw @ frames.quat_to_rotmat(q / np.linalg.norm(q)) @ Rb
        assert back.q_n_b.tolist() == frames.rotmat_to_quat(R_n_b).tolist()
        assert back.p_n.tolist() == (Rw @ np.array([p.x, p.y, p.z])).tolist()
        assert back.v_eb_n.tolist() == (R_n_b @ Rb @ np.array([v.x, v.y, v.z])).tolist()
        assert back.omega_eb_b.tolist() == (Rb @ np.array([w.x, w.y, w.z])).tolist()


def test_odometry_covariances_not_asked_for_are_not_read(kit):
    nav = make_nav()
    msg = ad.nav_solution_to_odometry(kit, nav, 'enu')
    whole = ad.nav_solution_from_odometry(msg)
    msg.pose.covariance[:] = np.nan  # a pose covariance the reader has no use for
    motion = ad.nav_solution_from_odometry(msg, covariances=('velocity',))
    assert motion.P_pose is None and motion.P_omega_b is None
    for name in ('p_n', 'v_eb_n', 'q_n_b', 'omega_eb_b', 'P_v_n'):
        assert np.array_equal(getattr(motion, name), getattr(whole, name)), name
    with pytest.raises(ad.MessageError, match='pose.covariance'):
        ad.nav_solution_from_odometry(msg)


def test_odometry_enu_values_are_rep103(kit):
    # Heading north at 1 m/s, 5 m deep, 10 m north and 20 m east of the datum.
    nav = NavSolution(t=0.0, p_n=np.array([10.0, 20.0, 5.0]), v_eb_n=np.array([1.0, 0.0, 0.0]),
                      q_n_b=frames.euler_to_quat(0.0, 0.0, 0.0), omega_eb_b=np.array(
                          [0.0, 0.0, 0.1]))
    msg = ad.nav_solution_to_odometry(kit, nav, 'enu')
    assert (msg.header.frame_id, msg.child_frame_id) == ('map', 'base_link')
    p = msg.pose.pose.position
    np.testing.assert_allclose([p.x, p.y, p.z], [20.0, 10.0, -5.0])
    o = msg.pose.pose.orientation
    _, _, yaw_enu = frames.quat_to_euler([o.x, o.y, o.z, o.w])
    assert yaw_enu == pytest.approx(np.pi / 2)  # facing north is ENU yaw +90°
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    np.testing.assert_allclose([v.x, v.y, v.z], [1.0, 0.0, 0.0], atol=1e-15)
    # A positive NED yaw rate (turning to starboard) is a negative FLU yaw rate.
    assert w.z == pytest.approx(-0.1)
    assert msg.pose.covariance[0] == 0.0  # unknown covariance is all zeros
    ned = ad.nav_solution_to_odometry(kit, nav, 'ned')
    assert (ned.header.frame_id, ned.child_frame_id) == ('map_ned', 'base_link_frd')
    assert ned.pose.pose.position.x == 10.0


@pytest.mark.parametrize('frame', ['', 'imu', 'imu_link', 'a_longer_imu_frame'])
def test_imu_cdr_reader_equals_the_message_path(frame):
    from model_aided_nav.io.bagio import jazzy_typestore
    from rclpy.serialization import serialize_message
    typestore, R = jazzy_typestore(), frames.euler_to_rotmat(0.01, -0.02, np.pi / 2)
    for k, convention in enumerate(('flu', 'frd')):
        omega, f = RNG.normal(size=3), RNG.normal(size=3) + [0.0, 0.0, 9.81]
        msg = raw_imu(ad.bag_kit(), omega, f, cov_omega=np.eye(3) * 1e-6)
        msg.header.frame_id, msg.header.stamp.sec = frame, -3 + k
        expected = ad.imu_from_msg(msg, convention, R, covariances=False)
        rclpy_msg = raw_imu(ad.rclpy_kit(), omega, f, cov_omega=np.eye(3) * 1e-6)
        rclpy_msg.header.frame_id, rclpy_msg.header.stamp.sec = frame, -3 + k
        for raw in (bytes(typestore.serialize_cdr(msg, 'sensor_msgs/msg/Imu')),
                    bytes(typestore.serialize_cdr(msg, 'sensor_msgs/msg/Imu',
                                                  little_endian=False)),
                    serialize_message(rclpy_msg)):
            got = ad.imu_cdr_reader(convention, R)(raw)
            assert got.t == expected.t
            np.testing.assert_array_equal(got.omega_ib_b, expected.omega_ib_b)
            np.testing.assert_array_equal(got.f_ib_b, expected.f_ib_b)


def test_imu_cdr_reader_rejects_bad_bytes_naming_the_field():
    from model_aided_nav.io.bagio import jazzy_typestore
    serialize = jazzy_typestore().serialize_cdr
    good = bytes(serialize(raw_imu(ad.bag_kit(), [0.0] * 3, [0.0, 0.0, 9.8]),
                           'sensor_msgs/msg/Imu'))
    with pytest.raises(ad.MessageError, match='truncated'):
        ad.imu_cdr_reader()(good[:-1])
    with pytest.raises(ad.MessageError, match='not a CDR'):
        ad.imu_cdr_reader()(b'\x07' + good[1:])
    for field, omega, f in (('angular_velocity', [np.nan, 0.0, 0.0], [0.0, 0.0, 9.8]),
                            ('linear_acceleration', [0.0] * 3, [0.0, np.inf, 9.8])):
        raw = bytes(serialize(raw_imu(ad.bag_kit(), omega, f), 'sensor_msgs/msg/Imu'))
        with pytest.raises(ad.MessageError) as err:
            ad.imu_cdr_reader()(raw)
        assert err.value.field == field


def test_imu_cdr_bulk_reader_gives_the_per_message_samples_to_the_bit():
    from model_aided_nav.io.bagio import jazzy_typestore
    from rclpy.serialization import serialize_message
    serialize = jazzy_typestore().serialize_cdr
    R = frames.euler_to_rotmat(0.01, -0.02, np.pi / 2)
    raws, decodable = [], []
    for i in range(60):
        frame = ('imu', 'imu_link', '', 'imu')[i % 4]  # three layouts, interleaved
        omega, f = RNG.normal(size=3), RNG.normal(size=3) + [0.0, 0.0, 9.81]
        if i in (7, 31):
            omega[i % 3] = np.nan
        if i == 44:
            f[1] = np.inf
        msg = raw_imu(ad.bag_kit(), omega, f)
        msg.header.frame_id = frame
        msg.header.stamp.sec, msg.header.stamp.nanosec = -2 + i, (i * 7_654_321) % 10 ** 9
        little = i % 9 != 5
        raws.append(bytes(serialize(msg, 'sensor_msgs/msg/Imu', little_endian=little)))
        decodable.append(little and i not in (7, 31, 44))
    rclpy_msg = raw_imu(ad.rclpy_kit(), [0.1, 0.2, 0.3], [0.0, 0.0, 9.8])
    raws += [serialize_message(rclpy_msg), raws[3][:-1], b'\x07' + raws[3][1:]]
    decodable += [True, False, False]
    for convention in ('flu', 'frd'):
        one = ad.imu_cdr_reader(convention, R)
        stamps, items = ad.imu_cdr_bulk_reader(convention, R)(raws)
        assert [s is not None for s in stamps] == decodable
        for raw, stamp, item in zip(raws, stamps, items, strict=True):
            if stamp is None:  # left as it was, for the per-message reader
                assert item is raw
                continue
            expected = one(raw)
            _, sec, nanosec, _ = cdr.read_header(raw)
            assert stamp == sec * 1_000_000_000 + nanosec
            assert item.t == expected.t
            assert item.omega_ib_b.tolist() == expected.omega_ib_b.tolist()
            assert item.f_ib_b.tolist() == expected.f_ib_b.tolist()
    assert ad.imu_cdr_bulk_reader()([]) == ([], [])


@pytest.mark.parametrize('convention, world, body', [
    ('enu', None, None), ('ned', None, None), ('enu', 'odom', 'b'), ('ned', 'w', 'vehicle_7')])
def test_odometry_encoder_bytes_equal_the_serialized_message(convention, world, body):
    from model_aided_nav.io.bagio import jazzy_typestore
    from rclpy.serialization import deserialize_message
    kit, typestore = ad.bag_kit(), jazzy_typestore()
    encode = ad.OdometryEncoder(convention, world, body)  # frame names of every padding
    unknown = NavSolution(t=-3.000000001, p_n=np.array([1.0, 2.0, 3.0]), v_eb_n=np.zeros(3),
                          q_n_b=frames.euler_to_quat(0.0, 0.0, 3.0), omega_eb_b=np.zeros(3))
    for nav in (make_nav(), make_nav(yaw=-2.0), unknown):
        expected = typestore.serialize_cdr(
            ad.nav_solution_to_odometry(kit, nav, convention, world, body),
            'nav_msgs/msg/Odometry')
        assert encode(nav) == bytes(expected)
        # rclpy leaves its padding bytes unset, so its own bytes differ there: compare messages.
        built = ad.nav_solution_to_odometry(ad.rclpy_kit(), nav, convention, world, body)
        assert deserialize_message(encode(nav), type(built)) == built


@pytest.mark.parametrize('convention, world, body', [
    ('enu', None, None), ('ned', None, None), ('enu', 'odom', 'b'), ('ned', 'w', 'vehicle_7')])
def test_odometry_reader_of_bytes_gives_the_message_path_to_the_bit(convention, world, body):
    from model_aided_nav.io.bagio import jazzy_typestore
    from rclpy.serialization import serialize_message
    kit, typestore = ad.bag_kit(), jazzy_typestore()
    encode = ad.OdometryEncoder(convention, world, body)
    unknown = NavSolution(t=-3.000000001, p_n=np.array([1.0, 2.0, 3.0]), v_eb_n=np.zeros(3),
                          q_n_b=frames.euler_to_quat(0.0, 0.0, 3.0), omega_eb_b=np.zeros(3))
    for nav in (make_nav(), make_nav(yaw=-2.0), unknown):
        msg = ad.nav_solution_to_odometry(kit, nav, convention, world, body)
        raw, position, q = encode.with_pose(nav)
        assert raw == encode(nav)
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        assert [float(x) for x in position] == [p.x, p.y, p.z]
        assert [float(x) for x in q] == [o.x, o.y, o.z, o.w]
        rclpy_msg = ad.nav_solution_to_odometry(ad.rclpy_kit(), nav, convention, world, body)
        for data in (raw, bytes(typestore.serialize_cdr(msg, 'nav_msgs/msg/Odometry',
                                                        little_endian=False)),
                     serialize_message(rclpy_msg)):
            for covariances in (ad.odometry.COVARIANCES, ('velocity',)):
                expected = ad.nav_solution_from_odometry(msg, convention, covariances)
                got = ad.nav_solution_from_odometry(data, convention, covariances)
                assert got.t == expected.t
                for name in ('p_n', 'v_eb_n', 'q_n_b', 'omega_eb_b', 'P_pose', 'P_v_n',
                             'P_omega_b'):
                    a, b = getattr(got, name), getattr(expected, name)
                    assert (a is None and b is None) or a.tolist() == b.tolist(), name


def test_odometry_reader_of_bytes_names_what_is_wrong():
    raw = ad.OdometryEncoder('enu')(make_nav())
    for size in range(len(raw)):  # cut anywhere
        with pytest.raises(ad.MessageError, match='truncated|not a CDR'):
            ad.nav_solution_from_odometry(raw[:size])
    with pytest.raises(ad.MessageError, match='not a CDR'):
        ad.nav_solution_from_odometry(b'\x07' + raw[1:])
    head = len(raw) - 85 * 8  # the stamp and frame names, then 85 doubles
    for k, field in ((1, 'pose.pose.position'), (3, 'pose.pose.orientation'),
                     (7, 'pose.covariance'), (45, 'twist.twist.linear'),
                     (49, 'twist.covariance')):
        bad = bytearray(raw)
        bad[head + 8 * k:head + 8 * k + 8] = np.array(np.nan).tobytes()
        with pytest.raises(ad.MessageError) as err:
            ad.nav_solution_from_odometry(bytes(bad))
        assert err.value.field == field


@pytest.mark.parametrize('frame_id', ['', 'imu', 'imu_link', 'imu_link_7'])
def test_imu_encoder_bytes_equal_the_serialized_message(frame_id):
    from model_aided_nav.io.bagio import jazzy_typestore
    kit, typestore = ad.bag_kit(), jazzy_typestore()
    encode = ad.ImuEncoder(frame_id)  # frame names of every padding
    rng = np.random.default_rng(4)
    for t, cov in ((12.345678901, None), (-3.000000001, np.diag([1e-6, 2e-6, 3e-6]))):
        sample = ImuSample(t=t, omega_ib_b=rng.normal(size=3), f_ib_b=rng.normal(size=3),
                           cov_omega=cov, cov_f=None if cov is None else 2.0 * cov)
        expected = typestore.serialize_cdr(ad.imu_to_msg(kit, sample, frame_id, 'flu'),
                                           'sensor_msgs/msg/Imu')
        assert encode(sample) == bytes(expected)


@pytest.mark.parametrize('convention', ['enu', 'ned'])
def test_odometry_encoder_float_path_matches_the_full_one(convention):
    """``hold`` + ``encode`` (ins_node, every IMU sample) give ``__call__``'s message."""
    from model_aided_nav.core.strapdown import NavState
    encode = ad.OdometryEncoder(convention)
    for nav in (make_nav(), make_nav(yaw=-2.9), replace(make_nav(yaw=1.6), P_v_n=None)):
        state = NavState.from_arrays(0.9, 0.2, -30.0, nav.v_eb_n, nav.q_n_b)
        encode.hold(nav.P_pose, nav.P_v_n, nav.P_omega_b)
        fast = encode.encode(nav.t, tuple(nav.p_n), state, tuple(nav.omega_eb_b))
        full = encode(nav)
        head = len(full) - 85 * 8  # stamp and frame names, then 85 doubles
        assert fast[:head] == full[:head]
        np.testing.assert_allclose(np.frombuffer(fast[head:], '<f8'),
                                   np.frombuffer(full[head:], '<f8'), rtol=1e-12, atol=1e-15)


def test_odometry_bad_convention_names_the_parameter(kit):
    with pytest.raises(ValueError, match='output_convention'):
        ad.nav_solution_to_odometry(kit, make_nav(), 'nwu')


def test_dvl_twist_flu_to_frd_and_nan_passes(kit):
    sample = VelocitySample(t=3.0, v=np.array([1.0, -0.1, 0.05]), cov_v=np.diag([1e-4] * 3))
    msg = ad.velocity_to_twist(kit, sample, 'dvl_link', 'flu')
    assert serializes(kit, msg)
    assert (msg.twist.twist.linear.y, msg.twist.twist.linear.z) == (0.1, -0.05)
    back = ad.velocity_from_twist(msg, 'flu')
    np.testing.assert_allclose(back.v, sample.v)
    np.testing.assert_allclose(back.cov_v, sample.cov_v)
    assert back.cov_omega is None
    no_lock = ad.velocity_from_twist(ad.velocity_to_twist(
        kit, VelocitySample(t=4.0, v=np.full(3, np.nan)), 'dvl_link'))
    assert np.all(np.isnan(no_lock.v)) and no_lock.cov_v is None


def dvl_twist(kit, covariance):
    twist = kit.new('geometry_msgs/msg/Twist', linear=kit.vector3([1.0, 0.2, -0.05]),
                    angular=kit.vector3([0.0, 0.0, 0.0]))
    return kit.new('geometry_msgs/msg/TwistWithCovarianceStamped',
                   header=kit.header(ad.sec_to_ns(3.0), 'dvl_link'),
                   twist=kit.new('geometry_msgs/msg/TwistWithCovariance', twist=twist,
                                 covariance=np.asarray(covariance, dtype=float).ravel()))


def test_dvl_unused_angular_block_marked_minus_one_is_not_provided(kit):
    """REP-145 per block: a driver's -1 diagonal on the angular block leaves the velocity's."""
    cov = np.diag([4e-5, 4e-5, 4e-5, -1.0, -1.0, -1.0])
    sample = ad.velocity_from_twist(dvl_twist(kit, cov), 'flu')
    np.testing.assert_allclose(sample.cov_v, np.eye(3) * 4e-5)
    assert sample.cov_omega is None and sample.cov_error == ''
    # -1 in the linear block's first element: the velocity's is not provided, not malformed.
    cov[0, 0] = -1.0
    sample = ad.velocity_from_twist(dvl_twist(kit, cov), 'flu')
    assert sample.cov_v is None and sample.cov_error == ''


@pytest.mark.parametrize('linear', [np.diag([1e-4, -1e-4, 1e-4]),
                                    np.array([[1e-4, 5e-5, 0.0], [0.0, 1e-4, 0.0],
                                              [0.0, 0.0, 1e-4]]),
                                    np.diag([1e-4, np.nan, 1e-4])])
def test_a_malformed_covariance_costs_the_covariance_not_the_measurement(kit, linear):
    cov = np.zeros((6, 6))
    cov[:3, :3] = linear
    sample = ad.velocity_from_twist(dvl_twist(kit, cov), 'flu')
    np.testing.assert_allclose(sample.v, [1.0, -0.2, 0.05])
    assert sample.cov_v is None and 'twist.covariance' in sample.cov_error
    fix = kit.new('sensor_msgs/msg/NavSatFix', header=kit.header(0, 'usbl'),
                  status=kit.new('sensor_msgs/msg/NavSatStatus', status=0, service=0),
                  latitude=60.0, longitude=10.0, altitude=-5.0,
                  position_covariance=linear.ravel(), position_covariance_type=3)
    fix = ad.fix_from_navsat(fix)
    assert fix.has_fix and fix.cov_ned is None and 'position_covariance' in fix.cov_error
    compass = ad.orientation_from_msg(raw_imu(kit, [0.0] * 3, [0.0] * 3,
                                              q=[0.0, 0.0, 0.0, 1.0], cov_q=linear.ravel()))
    assert compass.cov_att_n is None and 'orientation_covariance' in compass.cov_error


def test_world_twist_enu_current_to_ned(kit):
    # 0.1 m/s towards the east, published in map (ENU) as nav/current is.
    msg = ad.velocity_to_twist_stamped(kit, VelocitySample(t=0.0, v=np.array([0.0, 0.1, 0.0])),
                                       'map', 'enu', axes='world')
    assert serializes(kit, msg)
    assert msg.twist.linear.x == pytest.approx(0.1)
    back = ad.velocity_from_twist_stamped(msg, 'enu', axes='world')
    np.testing.assert_allclose(back.v, [0.0, 0.1, 0.0])
    with pytest.raises(ValueError, match='axes'):
        ad.velocity_from_twist_stamped(msg, 'enu', axes='map')


def test_pressure_to_depth(kit):
    sample = DepthSample(t=1.0, depth=10.0, var=0.01)
    msg = ad.depth_to_pressure(kit, sample, 'pressure_link', density_kg_m3=1027.0)
    assert serializes(kit, msg)
    assert msg.fluid_pressure == pytest.approx(101325.0 + 1027.0 * 9.80665 * 10.0)
    back = ad.depth_from_pressure(msg, density_kg_m3=1027.0)
    assert back.depth == pytest.approx(10.0) and back.var == pytest.approx(0.01)
    unknown = kit.new('sensor_msgs/msg/FluidPressure', header=kit.header(0, ''),
                      fluid_pressure=101325.0, variance=0.0)
    assert ad.depth_from_pressure(unknown).var is None
    bad = kit.new('sensor_msgs/msg/FluidPressure', header=kit.header(0, ''),
                  fluid_pressure=float('inf'), variance=0.0)
    with pytest.raises(ad.MessageError, match='fluid_pressure'):
        ad.depth_from_pressure(bad)
    negative = kit.new('sensor_msgs/msg/FluidPressure', header=kit.header(0, ''),
                       fluid_pressure=111325.0, variance=-4.0)
    depth = ad.depth_from_pressure(negative)  # costs the variance, not the depth
    assert depth.depth > 0.9 and depth.var is None and 'variance' in depth.cov_error


def test_navsat_fix_covariance_enu_to_ned(kit):
    fix = FixSample(t=5.0, lat=np.radians(63.4), lon=np.radians(10.4), h=-50.0,
                    cov_ned=np.diag([4.0, 1.0, 9.0]))
    msg = ad.fix_to_navsat(kit, fix, 'usbl')
    assert serializes(kit, msg)
    assert list(msg.position_covariance[[0, 4, 8]]) == [1.0, 4.0, 9.0]  # ENU: east first
    back = ad.fix_from_navsat(msg)
    np.testing.assert_allclose([back.lat, back.lon, back.h], [fix.lat, fix.lon, fix.h],
                               atol=1e-15)
    np.testing.assert_allclose(back.cov_ned, fix.cov_ned)
    assert back.has_fix


def test_navsat_status_and_bad_fields(kit):
    def navsat(status, lat, cov_type=0):
        return kit.new('sensor_msgs/msg/NavSatFix', header=kit.header(0, ''),
                       status=kit.new('sensor_msgs/msg/NavSatStatus', status=status, service=1),
                       latitude=lat, longitude=10.0, altitude=0.0,
                       position_covariance=np.zeros(9), position_covariance_type=cov_type)
    assert not ad.fix_from_navsat(navsat(-1, float('nan'))).has_fix
    assert ad.fix_from_navsat(navsat(0, 60.0)).cov_ned is None
    with pytest.raises(ad.MessageError, match='latitude'):
        ad.fix_from_navsat(navsat(0, 95.0))


def test_fixes_decoded_together_are_each_fix_as_read_alone():
    from model_aided_nav.io.bagio import jazzy_typestore
    store, kit = jazzy_typestore(), ad.bag_kit()
    rng = np.random.default_rng(3)

    def navsat(frame, status=0, lat=63.4, cov=None, cov_type=2):
        A = rng.normal(size=(3, 3))
        cov = A @ A.T if cov is None else np.asarray(cov, float)
        return kit.new('sensor_msgs/msg/NavSatFix',
                       header=kit.header(int(rng.integers(0, 2 ** 40)), frame),
                       status=kit.new('sensor_msgs/msg/NavSatStatus', status=status, service=1),
                       latitude=lat + rng.normal(), longitude=10.0 + rng.normal(),
                       altitude=rng.normal(-50.0, 10.0), position_covariance=cov.ravel(),
                       position_covariance_type=cov_type)
    asymmetric = np.diag([1.0, 2.0, 3.0])
    asymmetric[0, 1] = 1e-3
    slightly = np.diag([1.0, 2.0, 3.0])
    slightly[0, 1] = 1e-10  # within the tolerance: taken as it is
    messages = [navsat(frame) for frame in ('usbl', 'gps_link', '', 'usbl') for _ in range(5)]
    messages += [navsat('usbl', status=-1, lat=float('nan')), navsat('usbl', cov_type=0),
                 navsat('usbl', cov=-np.eye(3)), navsat('usbl', cov=np.zeros((3, 3))),
                 navsat('usbl', cov=asymmetric), navsat('usbl', cov=slightly),
                 navsat('usbl', cov=np.diag([1.0, -1.0, 1.0])),
                 navsat('gps', cov=np.full((3, 3), np.nan))]
    messages = [messages[i] for i in rng.permutation(len(messages))]

    def serialized(messages):
        return [bytes(store.serialize_cdr(m, m.__msgtype__)) for m in messages]

    def read(messages):
        raws = serialized(messages)
        return ad.fixes_from_cdr(raws, lambda i: store.deserialize_cdr(raws[i],
                                                                        messages[i].__msgtype__))
    for field, bad in (('latitude', navsat('gps', lat=float('inf'))),
                       ('latitude', navsat('gps', lat=95.0)), ('longitude', navsat('gps')),
                       ('altitude', navsat('gps'))):
        if field == 'longitude':
            bad.longitude = -180.5
        if field == 'altitude':
            bad.altitude = float('nan')
        with pytest.raises(ad.MessageError) as alone:
            ad.fix_from_navsat(bad)
        with pytest.raises(ad.MessageError, match=field) as together:
            read(messages[:7] + [bad] + messages[7:])
        assert str(together.value) == str(alone.value)
    t, lat, lon, h, cov = read(messages)
    alone = [ad.fix_from_navsat(m) for m in messages]
    assert np.array_equal(t, [f.t for f in alone])
    assert np.array_equal(np.column_stack((lat, lon, h)), [(f.lat, f.lon, f.h) for f in alone],
                          equal_nan=True)
    assert np.array_equal(cov, [np.full((3, 3), np.nan) if f.cov_ned is None else f.cov_ned
                                for f in alone], equal_nan=True)
    assert np.isnan(cov).all(axis=(1, 2)).sum() == 7  # no fix, unknown, -1, 0, 2 bad, NaN


def test_joint_state_mapping(kit):
    joint_map = {'propeller': ad.JointSpec('thruster_0', 'velocity', scale=-0.5),
                 'rudder': ad.JointSpec('fin_upper', 'position'),
                 'stern_plane': ad.JointSpec('fin_port', 'position')}
    sample = ActuatorSample(t=2.0, values={'propeller': 150.0, 'rudder': 0.1})
    msg = ad.actuators_to_joint_state(kit, sample, joint_map)
    assert serializes(kit, msg)
    assert list(msg.name) == ['thruster_0', 'fin_upper']
    assert msg.velocity[0] == pytest.approx(-300.0)
    back = ad.actuators_from_joint_state(msg, joint_map)
    assert back.values == pytest.approx({'propeller': 150.0, 'rudder': 0.1})
    bad = kit.new('sensor_msgs/msg/JointState', header=kit.header(0, ''), name=['rudder'],
                  position=np.array([]), velocity=np.array([]), effort=np.array([]))
    with pytest.raises(ad.MessageError, match='position'):
        ad.actuators_from_joint_state(bad)
    # a non-finite joint is left out and named; the others are kept
    msg.velocity[0] = float('nan')
    back = ad.actuators_from_joint_state(msg, joint_map)
    assert back.values == pytest.approx({'rudder': 0.1}) and back.non_finite == ('propeller',)
    msg.position[1] = float('inf')
    with pytest.raises(ad.MessageError, match=r'velocity\[thruster_0\], position\[fin_upper\]'):
        ad.actuators_from_joint_state(msg, joint_map)
    with pytest.raises(ValueError, match="joint 'x': field"):
        ad.JointSpec('x', 'effort')


def test_range_validity(kit):
    def reading(r):
        return kit.new('sensor_msgs/msg/Range', header=kit.header(0, 'dvl'), radiation_type=0,
                       field_of_view=0.1, min_range=0.5, max_range=80.0, range=r,
                       variance=0.0)
    assert ad.range_from_msg(reading(12.0)).range == 12.0
    assert np.isnan(ad.range_from_msg(reading(float('inf'))).range)
    assert np.isnan(ad.range_from_msg(reading(100.0)).range)


def test_diagnostics_and_string(kit):
    statuses = [HealthStatus('fusion: dvl', 1, 'rejected 3', {'rejected': 3, 'rate_hz': 4.9876}),
                HealthStatus('fusion: imu', 0, 'ok')]
    msg = ad.diagnostic_array(kit, 7.5, statuses)
    assert serializes(kit, msg)
    assert [level_of(s) for s in msg.status] == [1, 0]
    assert [(kv.key, kv.value) for kv in msg.status[0].values] == [('rejected', '3'),
                                                                  ('rate_hz', '4.9876')]
    assert ad.string_msg(kit, 'dvl').data == 'dvl'


def test_bias_vectors_flip_to_flu(kit):
    msg = ad.vector_to_vector3_stamped(kit, 1.0, np.array([1.0, 2.0, 3.0]), 'base_link',
                                       ad.ENU.R_body)
    assert serializes(kit, msg)
    t, v = ad.vector_from_vector3_stamped(msg, ad.ENU.R_body)
    np.testing.assert_allclose(v, [1.0, 2.0, 3.0])
    assert (msg.vector.y, msg.vector.z) == (-2.0, -3.0)


def test_stamps_round_trip_negative_and_large(kit):
    for ns in (0, 1, -1, 1_765_432_100_123_456_789):
        assert ad.stamp_to_ns(kit.time(ns)) == ns


@pytest.mark.parametrize('convention', ['enu', 'ned'])
def test_map_odom_and_odom_base_transforms_compose_to_the_map_pose(convention):
    """The /tf chain map -> odom -> base_link is the map pose, in either convention's axes."""
    from model_aided_nav.core.odom import OdomFrame
    kit = ad.bag_kit()
    conv = ad.get_convention(convention)
    odom = OdomFrame()
    R_b, p_b = frames.euler_to_rotmat(0.02, -0.01, 0.7), np.array([100.0, -40.0, 25.0])
    R_a = R_b @ frames.euler_to_rotmat(0.001, 0.0, 0.02)
    p_a = p_b + np.array([0.4, -0.3, 0.05])
    odom.jump((R_b.tolist(), p_b.tolist()), (R_a.tolist(), p_a.tolist()))
    R_o, p_o = odom.odom_pose(R_a.tolist(), p_a.tolist())

    def matrix(tr):
        q = tr.transform.rotation
        T = np.eye(4)
        T[:3, :3] = frames.quat_to_rotmat(np.array([q.x, q.y, q.z, q.w]))
        v = tr.transform.translation
        T[:3, 3] = [v.x, v.y, v.z]
        return T
    mo = ad.map_to_odom(kit, 5.0, odom.R, odom.t, conv)
    ob = ad.odom_to_base(kit, 5.0, R_o, p_o, conv)
    mb = ad.map_to_base(kit, 5.0, R_a, p_a, conv)
    assert (mo.header.frame_id, mo.child_frame_id) == (conv.world_frame, conv.odom_frame)
    assert (ob.header.frame_id, ob.child_frame_id) == (conv.odom_frame, conv.body_frame)
    assert np.allclose(matrix(mo) @ matrix(ob), matrix(mb), atol=1e-9)
    # map -> base_link is the Odometry message's pose, axes and all.
    nav = NavSolution(t=5.0, p_n=p_a, v_eb_n=np.zeros(3), q_n_b=frames.rotmat_to_quat(R_a),
                      omega_eb_b=np.zeros(3))
    pose = ad.nav_solution_to_odometry(kit, nav, conv).pose.pose
    q = pose.orientation
    assert np.allclose(matrix(mb)[:3, 3], [pose.position.x, pose.position.y, pose.position.z])
    assert np.allclose(matrix(mb)[:3, :3], frames.quat_to_rotmat(np.array([q.x, q.y, q.z, q.w])))
    of_pose = ad.pose_transform(kit, ad.nav_solution_to_odometry(kit, nav, conv))
    assert repr(of_pose) == repr(ad.map_to_base(kit, 5.0, frames.quat_to_rotmat(nav.q_n_b),
                                                nav.p_n, conv))
    message = ad.tf_message(kit, [mo, ob])
    assert message.__msgtype__ == 'tf2_msgs/msg/TFMessage' and len(message.transforms) == 2
