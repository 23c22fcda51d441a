import numpy as np
import pytest

from model_aided_nav.core import aiding, earth, strapdown

RNG = np.random.default_rng(7)


def test_normal_gravity_published_values():
    # NIMA TR8350.2 Table 3.4: equator and poles on the ellipsoid.
    assert earth.normal_gravity(0.0) == pytest.approx(9.7803253359, abs=1e-10)
    assert earth.normal_gravity(np.pi / 2) == pytest.approx(9.8321849378, abs=1e-10)
    assert earth.normal_gravity(-np.pi / 2) == pytest.approx(9.8321849378, abs=1e-10)


def test_normal_gravity_agrees_with_the_series_formula():
    # The truncated series of the 1980 gravity formula, good to about 1e-5 m/s².
    lat = np.radians(np.arange(-90.0, 91.0, 5.0))
    s1, s2 = np.sin(lat) ** 2, np.sin(2.0 * lat) ** 2
    series = 9.780327 * (1.0 + 0.0053024 * s1 - 0.0000058 * s2)
    np.testing.assert_allclose(earth.normal_gravity(lat), series, atol=2e-5)


def test_somigliana_derived_constants():
    # k is published; it must agree with its definition from the other published constants.
    assert earth.K_SOMIGLIANA == pytest.approx(
        earth.B * earth.GAMMA_P / (earth.A * earth.GAMMA_E) - 1.0, abs=1e-11)
    assert earth.M_GRAVITY == pytest.approx(0.00344978650684, abs=1e-13)
    assert earth.E2 == pytest.approx(6.69437999014e-3, abs=1e-14)


def test_height_correction_is_the_free_air_gradient():
    # About 3.086e-6 m/s² per metre; under water (h < 0) gravity grows.
    delta = earth.normal_gravity(0.7, 0.0) - earth.normal_gravity(0.7, 1000.0)
    assert delta == pytest.approx(3.086e-3, rel=0.01)
    assert earth.normal_gravity(0.7, -500.0) > earth.normal_gravity(0.7, 0.0)
    np.testing.assert_allclose(earth.gravity_n(0.7, 0.0), [0.0, 0.0,
                                                           earth.normal_gravity(0.7)])


def test_radii_of_curvature_at_equator_and_pole():
    R_N, R_E = earth.radii_of_curvature(0.0)
    assert R_N == pytest.approx(earth.A * (1 - earth.E2), abs=1e-6)
    assert R_E == pytest.approx(earth.A, abs=1e-6)
    R_N, R_E = earth.radii_of_curvature(np.pi / 2)
    assert R_N == pytest.approx(R_E, abs=1e-6)
    assert R_E == pytest.approx(earth.A ** 2 / earth.B, abs=1e-6)


def test_earth_rate_and_transport_rate():
    lat = np.radians(63.4)
    w = earth.earth_rate_n(lat)
    assert np.linalg.norm(w) == pytest.approx(earth.OMEGA_IE, rel=1e-15)
    assert w[1] == 0.0 and w[2] < 0.0  # the rotation axis points north and up
    np.testing.assert_allclose(earth.earth_rate_n(np.pi / 2), [0.0, 0.0, -earth.OMEGA_IE],
                               atol=1e-20)
    # East at 2 m/s on the equator at depth 100 m: the frame turns about north.
    rho = earth.transport_rate_n(0.0, -100.0, [0.0, 2.0, 0.0])
    np.testing.assert_allclose(rho, [2.0 / (earth.A - 100.0), 0.0, 0.0], atol=1e-20)
    R_N, _ = earth.radii_of_curvature(lat)
    rho = earth.transport_rate_n(lat, 0.0, [1.5, 0.0, 0.0])
    np.testing.assert_allclose(rho, [0.0, -1.5 / R_N, 0.0], atol=1e-20)


def test_ecef_known_points():
    np.testing.assert_allclose(earth.geodetic_to_ecef(0.0, 0.0, 0.0), [earth.A, 0.0, 0.0])
    np.testing.assert_allclose(earth.geodetic_to_ecef(np.pi / 2, 0.3, 0.0), [0.0, 0.0, earth.B],
                               atol=1e-6)
    lat, lon, h = earth.ecef_to_geodetic([0.0, 0.0, -earth.B - 10.0])
    assert lat == pytest.approx(-np.pi / 2) and h == pytest.approx(10.0, abs=1e-6)


def test_geodetic_ecef_round_trip():
    lat = RNG.uniform(-np.pi / 2, np.pi / 2, 500)
    lon = RNG.uniform(-np.pi, np.pi, 500)
    h = RNG.uniform(-11000.0, 10000.0, 500)
    back = earth.ecef_to_geodetic(earth.geodetic_to_ecef(lat, lon, h))
    np.testing.assert_allclose(back[0], lat, atol=1e-14)
    np.testing.assert_allclose(np.angle(np.exp(1j * (back[1] - lon))), 0.0, atol=1e-14)
    np.testing.assert_allclose(back[2], h, atol=1e-7)


def test_local_ned_round_trip_and_scale():
    datum = earth.Datum(np.radians(59.4), np.radians(10.5), 0.0)
    p_n = RNG.uniform(-20000.0, 20000.0, (100, 3)) * np.array([1.0, 1.0, 0.02])
    lat, lon, h = earth.ned_to_geodetic(p_n, datum)
    np.testing.assert_allclose(earth.geodetic_to_ned(lat, lon, h, datum), p_n, atol=1e-7)
    np.testing.assert_allclose(earth.geodetic_to_ned(datum.lat, datum.lon, datum.h, datum),
                               0.0, atol=1e-9)
    # 1 m north and 1 m east near the datum, against the radii of curvature.
    R_N, R_E = earth.radii_of_curvature(datum.lat)
    north = earth.geodetic_to_ned(datum.lat + 1.0 / R_N, datum.lon, 0.0, datum)
    east = earth.geodetic_to_ned(datum.lat, datum.lon + 1.0 / (R_E * np.cos(datum.lat)), 0.0,
                                 datum)
    np.testing.assert_allclose(north, [1.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(east, [0.0, 1.0, 0.0], atol=1e-6)
    # Depth is down: 30 m under the datum.
    np.testing.assert_allclose(earth.geodetic_to_ned(datum.lat, datum.lon, -30.0, datum),
                               [0.0, 0.0, 30.0], atol=1e-9)


def test_navigation_frame_rate_of_one_state_is_the_array_functions_to_the_bit():
    for _ in range(2000):
        nav = strapdown.NavState(RNG.uniform(-1.5, 1.5), RNG.uniform(-3.0, 3.0),
                                 -RNG.uniform(0.0, 3000.0), *(RNG.normal(size=3) * 3.0),
                                 0.0, 0.0, 0.0, 1.0)
        expected = earth.earth_rate_n(nav.lat) + \
            earth.transport_rate_n(nav.lat, nav.h, nav.v_eb_n)
        assert aiding.omega_in_n(nav).tolist() == expected.tolist()


def test_ned_frame_point_is_the_float_path_of_the_frame():
    datum = earth.Datum(np.radians(59.4), np.radians(10.5), 0.0)
    frame = earth.NedFrame(datum)
    lat, lon, h = earth.ned_to_geodetic(RNG.uniform(-20000.0, 20000.0, (50, 3)), datum)
    for point in zip(lat.tolist(), lon.tolist(), h.tolist(), strict=True):
        np.testing.assert_allclose(frame.point(*point), frame(*point), rtol=0, atol=1e-8)
        assert {type(x) for x in frame.point(*point)} == {float}


def test_geodetic_rates_match_small_displacements():
    lat, h = np.radians(-33.0), -250.0
    v = np.array([1.2, -0.7, 0.3])
    dlat, dlon, dh = earth.geodetic_rates(lat, h, v)
    R_N, R_E = earth.radii_of_curvature(lat)
    assert dlat * (R_N + h) == pytest.approx(1.2)
    assert dlon * (R_E + h) * np.cos(lat) == pytest.approx(-0.7)
    assert dh == pytest.approx(-0.3)


def test_bad_datum_names_the_field():
    with pytest.raises(ValueError, match='datum lat'):
        earth.Datum(2.0, 0.0)


def test_gravity_gradient_matches_finite_differences():
    for lat, h in ((0.3, 0.0), (1.04, -40.0), (-0.9, 2000.0)):
        d_lat, d_h = earth.normal_gravity_gradient(lat, h)
        fd_lat = (earth.normal_gravity(lat + 1e-6, h) - earth.normal_gravity(lat - 1e-6, h)) / 2e-6
        fd_h = (earth.normal_gravity(lat, h + 1.0) - earth.normal_gravity(lat, h - 1.0)) / 2.0
        assert d_lat == pytest.approx(fd_lat, rel=1e-6)
        assert d_h == pytest.approx(fd_h, rel=1e-6)
        assert d_h == pytest.approx(-2 * 9.8 / 6.37e6, rel=0.01)
