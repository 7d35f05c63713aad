"""Field pipeline maths: DLT, triangulation, smoothing, Eqs. 1-3, flight plane (gull_env.field)."""

import math
import sys

import numpy as np
import pytest
from rig import FPS, NOISE_PX, look_at, make_rig

from gull_env.core.coefficients import wrap_angle
from gull_env.field import (
    FLAT_BOARD,
    PAPER_SQUARE_M,
    VERTICAL_BOARD,
    calibrate_checkerboard,
    checkerboard_corners,
    dlt_calibrate,
    dlt_project,
    flight_angles,
    flip_dlt_y,
    matrix_to_dlt,
    reconstruct_flight,
    smooth,
    to_vertical_plane,
    triangulate,
    wrap_to_pi,
)

DEG = math.pi / 180


@pytest.fixture(scope="module")
def rig():
    return make_rig()


@pytest.fixture(scope="module")
def calibrated(rig):
    """DLT coefficients of both cameras from the checkerboard poses with 0.5 px noise."""
    obj = rig.calibration_object()
    uv = rig.project(obj)
    rng = np.random.default_rng(11)
    fits = [dlt_calibrate(obj, uv[k] + NOISE_PX * rng.standard_normal(uv[k].shape)) for k in range(2)]
    return np.array([f[0] for f in fits]), np.array([f[1] for f in fits]), obj.shape[0]


# --------------------------------------------------------------------------- calibration


def test_calibration_round_trip_without_noise(rig):
    obj = rig.calibration_object()
    for k, uv in enumerate(rig.project(obj)):
        L, rmse = dlt_calibrate(obj, uv)
        assert rmse < 1e-6
        flight_px = rig.points.reshape(-1, 3)
        assert np.abs(dlt_project(L, flight_px) - dlt_project(rig.L[k], flight_px)).max() < 1e-6


def test_calibration_is_normalised_far_from_the_origin(rig):
    """Hartley normalisation: world coordinates 2 km from the origin still give a sub-micropixel fit."""
    offset = np.array([2000.0, -1500.0, 30.0])
    obj = rig.calibration_object()
    for k, uv in enumerate(rig.project(obj)):
        P = np.append(rig.L[k], 1.0).reshape(3, 4)
        shifted = P @ np.r_[np.c_[np.eye(3), -offset], [[0, 0, 0, 1]]]  # same camera, world moved by offset
        L, rmse = dlt_calibrate(obj + offset, dlt_project(matrix_to_dlt(shifted), obj + offset))
        assert rmse < 1e-6
        assert np.abs(dlt_project(L, obj + offset) - uv).max() < 1e-6


def test_calibration_rmse_with_noise_is_the_noise_level(calibrated, rig):
    Ls, rmse, n = calibrated
    # per-point Euclidean RMSE of a least-squares fit with 11 parameters: sigma * sqrt(2) * sqrt(1 - 11 / 2n)
    expected = NOISE_PX * math.sqrt(2.0) * math.sqrt(1.0 - 11.0 / (2 * n))
    assert np.all(np.abs(rmse / expected - 1.0) < 0.1), rmse
    for k in range(2):  # the fitted cameras project the flight within a small fraction of the noise
        err = dlt_project(Ls[k], rig.points) - dlt_project(rig.L[k], rig.points)
        assert np.sqrt(np.mean(np.sum(err**2, axis=-1))) < 0.3


def test_calibration_rejects_bad_input(rig):
    board = checkerboard_corners() + np.array([1.0, 2.0, 3.0])
    uv = dlt_project(rig.L[0], board)
    with pytest.raises(ValueError, match="coplanar"):
        dlt_calibrate(board, uv)  # one board pose is a plane
    with pytest.raises(ValueError, match="collinear"):
        line = np.outer(np.arange(8.0), [1.0, 0.5, 0.2])
        dlt_calibrate(line, dlt_project(rig.L[0], line))
    obj = rig.calibration_object()
    good = dlt_project(rig.L[0], obj)
    with pytest.raises(ValueError, match="at least 6"):
        dlt_calibrate(obj[:5], good[:5])
    bad = good.copy()
    bad[7, 1] = np.nan
    with pytest.raises(ValueError, match="uv has a non-finite value.*row 7"):
        dlt_calibrate(obj, bad)
    with pytest.raises(ValueError, match=r"xyz must have shape \(n, 3\)"):
        dlt_calibrate(obj[:, :2], good)
    with pytest.raises(ValueError, match="points but uv has"):
        dlt_calibrate(obj, good[:-1])


def test_project_shapes_and_y_flip(rig):
    X = rig.points[0, 10]
    assert dlt_project(rig.L[0], X).shape == (2,)
    assert dlt_project(rig.L[0], rig.points).shape == (3, rig.t.size, 2)
    flipped = flip_dlt_y(rig.L[0], 1080)
    u, v = dlt_project(rig.L[0], X)
    assert dlt_project(flipped, X) == pytest.approx([u, 1080 - v], abs=1e-9)
    np.testing.assert_allclose(flip_dlt_y(flipped, 1080), rig.L[0], rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="11 DLT coefficients"):
        dlt_project(rig.L[0][:10], X)


# --------------------------------------------------------------------------- triangulation


def test_triangulation_without_noise(rig):
    uvs = rig.tracks(noise_px=0.0)
    for p in range(3):
        xyz, residual = triangulate(rig.L, uvs[:, :, p])
        assert np.abs(xyz - rig.points[p]).max() < 1e-9
        assert residual.max() < 1e-6
    one, r1 = triangulate(rig.L, uvs[:, 5, 0])  # one point, shape (K, 2)
    assert one.shape == (3,) and np.abs(one - rig.points[0, 5]).max() < 1e-9 and r1 < 1e-6


def test_triangulation_with_noise(rig, calibrated):
    uvs = rig.tracks(noise_px=NOISE_PX, seed=3)
    for Ls in (rig.L, calibrated[0]):  # the true cameras, then the noisy calibration
        for p in range(3):
            xyz, residual = triangulate(Ls, uvs[:, :, p])
            err = np.linalg.norm(xyz - rig.points[p], axis=1)
            assert err.mean() <= 0.015, err.mean()
            # 4 equations, 3 unknowns: the residual is small but not zero
            assert 0.05 < np.median(residual) < NOISE_PX * math.sqrt(2)


def test_triangulation_needs_two_views(rig):
    uvs = rig.tracks(noise_px=0.0)[:, :, 0].copy()
    uvs[1, 3] = np.nan  # camera 2 missed frame 3
    uvs[0, 4, 0] = np.nan  # camera 1 has half a point at frame 4: not seen
    xyz, residual = triangulate(rig.L, uvs)
    assert np.all(np.isnan(xyz[[3, 4]])) and np.all(np.isnan(residual[[3, 4]]))
    keep = np.setdiff1d(np.arange(rig.t.size), [3, 4])
    assert np.abs(xyz[keep] - rig.points[0, keep]).max() < 1e-9
    # a third camera above the others: frame 3 is then seen by cameras 1 and 3
    third = matrix_to_dlt(look_at(rig.centres.mean(axis=0) + [0.0, 0.0, 4.0], rig.points[0].mean(axis=0)))
    uv3 = dlt_project(third, rig.points[0])
    xyz3, _ = triangulate(np.vstack([rig.L, third]), np.concatenate([uvs, uv3[None]]))
    assert np.abs(xyz3[3] - rig.points[0, 3]).max() < 1e-9 and np.isfinite(xyz3[4]).all()


def test_triangulation_rejects_bad_shapes(rig):
    uvs = rig.tracks()[:, :, 0]
    with pytest.raises(ValueError, match="transpose"):
        triangulate(rig.L.T, uvs)
    with pytest.raises(ValueError, match="at least 2 cameras"):
        triangulate(rig.L[:1], uvs[:1])
    with pytest.raises(ValueError, match=r"uvs must have shape \(2, n_frames, 2\)"):
        triangulate(rig.L, uvs[:, :, :1])


# --------------------------------------------------------------------------- smoothing


def test_smooth_gives_values_and_per_second_rates():
    t = np.arange(120) / FPS
    rng = np.random.default_rng(5)
    truth = 1.5 - 0.2 * t + 0.8 * np.sin(2.0 * t)
    y = truth + 0.004 * rng.standard_normal(t.size)
    out = smooth(t, y)
    rate = -0.2 + 1.6 * np.cos(2.0 * t)  # [m/s]
    inner = slice(5, -5)
    assert np.sqrt(np.mean((out.values - truth) ** 2)) < 0.004  # less than the noise
    assert np.sqrt(np.mean((out.rates[inner] - rate[inner]) ** 2)) < 0.05
    # same result whatever the clock's origin and for a 2-D y
    shifted = smooth(t + 100.0, np.c_[y, 2 * y])
    np.testing.assert_allclose(shifted.values[:, 0], out.values, atol=1e-6)
    np.testing.assert_allclose(shifted.rates[:, 1], 2 * out.rates, atol=1e-4)


def test_smooth_bridges_short_gaps_only():
    t = np.arange(60) / FPS
    y = np.c_[np.sin(t), np.cos(t), t]
    y[10:13] = np.nan  # 3 missing frames: bridged
    y[30:34] = np.nan  # 4 missing frames: kept as a gap
    y[:2] = np.nan  # no extrapolation before the first sample
    out = smooth(t, y, max_gap=3)
    assert np.isfinite(out.values[10:13]).all()
    assert np.abs(out.values[10:13, 0] - np.sin(t[10:13])).max() < 1e-3
    assert np.isnan(out.values[30:34]).all() and np.isnan(out.rates[30:34]).all()
    assert np.isnan(out.values[:2]).all() and np.isfinite(out.values[2:10]).all()
    assert np.isnan(smooth(t, y, max_gap=2).values[10:13]).all()


def test_smooth_rejects_bad_input():
    t = np.arange(10) / FPS
    with pytest.raises(ValueError, match="strictly increasing"):
        smooth(t[::-1], t)
    with pytest.raises(ValueError, match="10 rows"):
        smooth(t, t[:-1])
    with pytest.raises(ValueError, match="infinite"):
        smooth(t, np.r_[t[:-1], np.inf])
    with pytest.raises(ValueError, match="max_gap"):
        smooth(t, t, max_gap=-1)


# --------------------------------------------------------------------------- angles (Eqs. 1-3)


def straight_flight(n=20, climb_deg=0.0, heading_deg=0.0, speed=5.0):
    """Root moving in a straight line; returns t and the root (n, 3)."""
    t = np.arange(n) / FPS
    c, h = math.radians(climb_deg), math.radians(heading_deg)
    direction = np.array([math.cos(c) * math.cos(h), math.cos(c) * math.sin(h), math.sin(c)])
    return t, np.array([1.0, 2.0, 1.5]) + speed * t[:, None] * direction


def chord(root, wing_deg, heading_deg=0.0, half=0.1):
    w, h = math.radians(wing_deg), math.radians(heading_deg)
    d = half * np.array([math.cos(w) * math.cos(h), math.cos(w) * math.sin(h), math.sin(w)])
    return root + d, root - d


@pytest.mark.parametrize("phi_method", ["spline", "backward"])
@pytest.mark.parametrize("theta_method", ["spline", "raw"])
def test_level_wing_in_level_flight(phi_method, theta_method):
    t, root = straight_flight()
    theta, phi, alpha = flight_angles(
        t, root, *chord(root, 0.0), phi_method=phi_method, theta_method=theta_method
    )
    np.testing.assert_allclose(np.c_[theta, phi, alpha], 0.0, atol=1e-9)


@pytest.mark.parametrize("phi_method", ["spline", "backward"])
@pytest.mark.parametrize("heading_deg", [0.0, 120.0, -150.0])
def test_five_degree_climb(phi_method, heading_deg):
    t, root = straight_flight(climb_deg=5.0, heading_deg=heading_deg)
    lead, trail = chord(root, 12.0, heading_deg)  # wing 12 deg nose-up
    theta, phi, alpha = flight_angles(t, root, lead, trail, phi_method=phi_method)
    np.testing.assert_allclose(phi, 5 * DEG, atol=1e-7)
    np.testing.assert_allclose(theta, 12 * DEG, atol=1e-7)
    np.testing.assert_allclose(alpha, 7 * DEG, atol=1e-7)


def test_backward_difference_is_eq2():
    t = np.arange(12) / FPS
    root = np.c_[5 * t, 0.3 * t, 1.0 - 4.9 * t**2]  # curving down
    _, phi, _ = flight_angles(t, root, *chord(root, 0.0), phi_method="backward", theta_method="raw")
    d = np.diff(root, axis=0)
    eq2 = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    np.testing.assert_allclose(phi[1:], eq2, atol=1e-12)
    assert phi[0] == phi[1]  # first frame: the forward difference
    _, phi_s, _ = flight_angles(t, root, *chord(root, 0.0))
    exact = np.arctan2(-9.8 * t, np.hypot(5.0, 0.3))  # no lag, unlike the frame difference
    np.testing.assert_allclose(phi_s[3:-3], exact[3:-3], atol=1e-3)
    # the spline's natural end condition (zero curvature) costs some accuracy at the two ends
    np.testing.assert_allclose(phi_s, exact, atol=0.02)
    assert np.abs(phi[3:-3] - exact[3:-3]).max() > 5 * np.abs(phi_s[3:-3] - exact[3:-3]).max()


def test_angles_wrap_into_minus_pi_pi():
    t, root = straight_flight(climb_deg=-20.0)
    lead, trail = chord(root, 174.0)  # the chord points backwards and a little up: theta ~ 174 deg
    theta, phi, alpha = flight_angles(t, root, lead, trail, theta_method="raw")
    np.testing.assert_allclose(theta, 174 * DEG, atol=1e-9)
    np.testing.assert_allclose(phi, -20 * DEG, atol=1e-7)
    np.testing.assert_allclose(alpha, -166 * DEG, atol=1e-7)  # 194 deg wrapped
    lead, trail = chord(root, -178.0)
    theta, _, alpha = flight_angles(t, root, lead, trail, theta_method="raw")
    np.testing.assert_allclose(theta, -178 * DEG, atol=1e-9)
    np.testing.assert_allclose(alpha, -158 * DEG, atol=1e-7)


def test_wrap_to_pi_matches_the_numba_wrap():
    a = np.r_[np.linspace(-12.0, 12.0, 2001), np.pi, -np.pi, 3 * np.pi, 0.0]
    np.testing.assert_allclose(wrap_to_pi(a), [wrap_angle(float(v)) for v in a], atol=1e-12)
    w = wrap_to_pi(a)
    assert np.all((w > -np.pi) & (w <= np.pi)) and wrap_to_pi(-np.pi) == np.pi
    assert np.isnan(wrap_to_pi(np.nan))


def test_alpha_recovered_from_noisy_tracks(rig, calibrated):
    uvs = rig.tracks(noise_px=NOISE_PX, seed=7)
    pts = [triangulate(calibrated[0], uvs[:, :, p])[0] for p in range(3)]
    theta, phi, alpha = flight_angles(rig.t, *pts)
    rmse = math.sqrt(np.mean(wrap_to_pi(alpha - rig.alpha) ** 2))
    assert rmse <= 2 * DEG, rmse / DEG
    assert math.sqrt(np.mean(wrap_to_pi(theta - rig.theta) ** 2)) <= 2 * DEG
    assert math.sqrt(np.mean(wrap_to_pi(phi - rig.phi) ** 2)) <= 2 * DEG
    # the smoothing is what makes it: the paper's raw per-frame angles are noisier
    _, _, raw = flight_angles(rig.t, *pts, phi_method="backward", theta_method="raw")
    assert math.sqrt(np.mean(wrap_to_pi(raw - rig.alpha) ** 2)) > 2 * rmse


# --------------------------------------------------------------------------- flight plane


def test_vertical_plane_of_the_rig(rig):
    plane_pts, plane = to_vertical_plane(rig.points[0])
    heading = rig.points[0, -1, :2] - rig.points[0, 0, :2]
    np.testing.assert_allclose(plane.axis_xy, heading / np.linalg.norm(heading), atol=1e-12)
    np.testing.assert_allclose(plane_pts[:, 0], rig.xp - rig.xp[0], atol=1e-12)
    np.testing.assert_allclose(plane_pts[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(plane_pts[:, 2], rig.z, atol=1e-12)
    lead = plane.apply(rig.points[1])
    angle = np.arctan2(lead[:, 2] - plane_pts[:, 2], lead[:, 0] - plane_pts[:, 0])
    np.testing.assert_allclose(angle, rig.theta, atol=1e-9)


def test_vertical_plane_sign_follows_the_flight():
    t, root = straight_flight(heading_deg=180.0)  # flying towards world -x
    plane_pts, plane = to_vertical_plane(root)
    assert plane.axis_xy == pytest.approx([-1.0, 0.0], abs=1e-12)
    assert np.all(np.diff(plane_pts[:, 0]) > 0) and plane_pts[0, 0] == 0.0
    with pytest.raises(ValueError, match="no horizontal motion"):
        to_vertical_plane(np.c_[np.zeros(5), np.zeros(5), np.arange(5.0)])
    with pytest.raises(ValueError, match="at least 2 valid frames"):
        to_vertical_plane(np.full((5, 3), np.nan))


def test_reconstruct_flight_keeps_the_longest_complete_run(rig):
    pts = [p.copy() for p in rig.points]
    pts[1][20:26] = np.nan  # leading edge lost for 6 frames: longer than the 3-frame bridge
    flight, report = reconstruct_flight(rig.t, *pts, theta_method="raw")
    assert (report.first, report.last) == (26, rig.t.size - 1)
    assert flight.t[0] == 0.0 and flight.x[0] == 0.0
    np.testing.assert_allclose(flight.t, rig.t[26:] - rig.t[26], atol=1e-12)
    np.testing.assert_allclose(flight.alpha, rig.alpha[26:], atol=0.01)  # phi from the spline of exact points
    pts[0][3::4] = np.nan  # root lost every 4th frame: bridged by the spline
    _, report = reconstruct_flight(rig.t, *pts)
    assert report.n_usable == rig.t.size - 26
    pts[1][::3] = np.nan
    pts[1][1::3] = np.nan
    with pytest.raises(ValueError, match="consecutive frames"):
        reconstruct_flight(rig.t, *pts, theta_method="raw")


# --------------------------------------------------------------------------- checkerboard


def test_checkerboard_corners_of_the_paper_board():
    c = checkerboard_corners()
    assert c.shape == (54, 3) and np.all(c[:, 2] == 0.0)  # 7 x 10 squares -> 6 x 9 inner corners
    assert c[1] - c[0] == pytest.approx([PAPER_SQUARE_M, 0.0, 0.0])  # OpenCV order: along a row first
    assert c[9] - c[0] == pytest.approx([0.0, PAPER_SQUARE_M, 0.0])
    assert c.max(axis=0)[:2] == pytest.approx([8 * 0.0905, 5 * 0.0905])
    assert checkerboard_corners((4, 3), 0.1).shape == (12, 3)
    with pytest.raises(ValueError, match="inner"):
        checkerboard_corners((1, 5))
    with pytest.raises(ValueError, match="square_m"):
        checkerboard_corners(square_m=0.0)


def test_board_rotations_make_z_vertical():
    for B in (VERTICAL_BOARD, FLAT_BOARD):
        np.testing.assert_allclose(B @ B.T, np.eye(3), atol=1e-15)
        assert np.linalg.det(B) == pytest.approx(1.0)
    assert pytest.approx([0.0, 0.0, -1.0]) == VERTICAL_BOARD @ [0.0, 1.0, 0.0]  # down the board is down
    assert pytest.approx([0.0, 0.0, -1.0]) == FLAT_BOARD @ [0.0, 0.0, 1.0]  # into a face-up board is down


def test_checkerboard_calibration_without_opencv_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "cv2", None)  # makes `import cv2` fail even where OpenCV is installed
    with pytest.raises(ImportError, match=r'pip install "gull-landing\[vision\]"'):
        calibrate_checkerboard([("cam1_000.png", "cam2_000.png")])
