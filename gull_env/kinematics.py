"""Field pipeline, paper Sec. 2.1: 2-D tracks from two cameras -> 3-D -> theta, phi, alpha.

Steps (the paper's, with the choices written down):

1. **DLT calibration** (:func:`dlt_calibrate`): 11 coefficients per camera from
   at least 6 known, non-coplanar 3-D points and their pixels. Hartley
   normalisation, then homogeneous linear least squares (SVD).
2. **Triangulation** (:func:`triangulate`): linear least squares over every
   camera that saw the point, refined by two reweighting passes so that each
   camera's equations are in pixels.
3. **Smoothing** (:func:`smooth`): a cubic smoothing spline per coordinate
   whose parameter is chosen by generalised cross-validation (GCV), fitted in
   frame units.
4. **Angles** (:func:`flight_angles`): Eqs. 1-3 with atan2, in (-pi, pi];
   :func:`to_vertical_plane` gives the x'-z flight plane of the model.

Conventions
-----------
* World frame: metres, **z vertical (up)**; x, y horizontal and otherwise free.
  theta and phi are angles to the horizontal plane, so they are only right if
  z is truly vertical (see :func:`calibrate_checkerboard` for how to get it).
* Image coordinates: pixels, **origin at the bottom-left corner, u to the
  right, v up** (the classic DLT and DLTdv5 convention). Every function here
  works in it; :mod:`gull_env.tracking_io` converts files whose y-origin is at
  the top (``v = image_height - y``) and :func:`flip_dlt_y` converts
  coefficients that were calibrated in the other convention.
* The 11 DLT coefficients L1..L11 map a world point (X, Y, Z) to pixels::

      u = (L1 X + L2 Y + L3 Z + L4) / (L9 X + L10 Y + L11 Z + 1)
      v = (L5 X + L6 Y + L7 Z + L8) / (L9 X + L10 Y + L11 Z + 1)

  i.e. the 3x4 camera matrix scaled so that its last entry is 1. The linear
  model has no lens distortion.
* Reprojection errors (calibration RMSE and triangulation residual) are the
  **per-point Euclidean** distance in pixels, sqrt(du^2 + dv^2), combined as a
  root mean square. With independent Gaussian pixel noise of sigma per
  coordinate this is about sqrt(2) * sigma.
* Angles are in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.interpolate import make_smoothing_spline

from .flight import Flight

__all__ = [
    "dlt_calibrate", "dlt_project", "dlt_to_matrix", "matrix_to_dlt", "flip_dlt_y", "triangulate",
    "smooth", "Smoothed", "flight_angles", "wrap_to_pi", "to_vertical_plane", "VerticalPlane",
    "reconstruct_flight", "FlightReport",
    "checkerboard_corners", "calibrate_checkerboard", "CheckerboardCalibration",
    "PAPER_BOARD_INNER", "PAPER_SQUARE_M", "VERTICAL_BOARD", "FLAT_BOARD",
    "MAX_GAP_FRAMES", "MIN_RUN_FRAMES", "VISION_HINT",
]

#: Longest run of missing frames [frames] that :func:`smooth` bridges by the spline.
MAX_GAP_FRAMES = 3
#: Fewest frames in a run that :func:`smooth` fits (``make_smoothing_spline`` needs 5).
MIN_RUN_FRAMES = 5
#: A point cloud whose smallest principal spread is below this fraction of the
#: largest is treated as coplanar by :func:`dlt_calibrate`.
COPLANAR_RATIO = 1e-3

# --------------------------------------------------------------------------- helpers


def _points(name: str, value, width: int, *, allow_nan: bool = False) -> np.ndarray:
    """``value`` as a float64 array of shape (n, width); ValueError naming ``name``."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} must have shape (n, {width}), got {arr.shape}")
    if not allow_nan and not np.all(np.isfinite(arr)):
        row = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ValueError(f"{name} has a non-finite value (NaN or inf) in row {row}")
    return arr


def _coefficients(name: str, value) -> np.ndarray:
    L = np.asarray(value, dtype=np.float64)
    if L.shape != (11,):
        raise ValueError(f"{name} must hold the 11 DLT coefficients of one camera, got shape {L.shape}")
    if not np.all(np.isfinite(L)):
        raise ValueError(f"{name} has a non-finite DLT coefficient")
    return L


def wrap_to_pi(a):
    """Wrap angles [rad] into (-pi, pi]; NaN stays NaN.

    The same formula as the numba ``gull_env.coefficients.wrap_angle``, for arrays.
    """
    a = np.asarray(a, dtype=np.float64)
    return a - 2.0 * np.pi * np.ceil((a - np.pi) / (2.0 * np.pi))


# --------------------------------------------------------------------------- DLT


def dlt_to_matrix(L) -> np.ndarray:
    """The 3x4 camera matrix of the 11 DLT coefficients (its [2, 3] entry is 1)."""
    L = _coefficients("L", L)
    return np.append(L, 1.0).reshape(3, 4)


def matrix_to_dlt(P) -> np.ndarray:
    """The 11 DLT coefficients of a 3x4 camera matrix (scaled so P[2, 3] = 1).

    ValueError when P[2, 3] is 0 (the world origin lies in the camera's focal
    plane), which the 11-coefficient form cannot express.
    """
    P = np.asarray(P, dtype=np.float64)
    if P.shape != (3, 4) or not np.all(np.isfinite(P)):
        raise ValueError(f"camera matrix must be a finite 3x4 array, got shape {P.shape}")
    scale = P[2, 3]
    if abs(scale) <= 1e-12 * np.abs(P).max():
        raise ValueError("camera matrix has P[2, 3] = 0 (world origin in the camera's focal plane); "
                         "move the world origin to express it as 11 DLT coefficients")
    return (P / scale).ravel()[:11]


def flip_dlt_y(L, image_height: float) -> np.ndarray:
    """Coefficients for the opposite image y-origin (top-left <-> bottom-left).

    If ``L`` gives (u, v) with one convention, the result gives
    (u, image_height - v). Applying it twice gives ``L`` back.
    """
    if not (math.isfinite(image_height) and image_height > 0):
        raise ValueError(f"image_height must be > 0 [px], got {image_height!r}")
    P = dlt_to_matrix(L)
    flip = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, float(image_height)], [0.0, 0.0, 1.0]])
    return matrix_to_dlt(flip @ P)


def _similarity(points: np.ndarray) -> np.ndarray:
    """Hartley normalisation: centroid to the origin, mean distance sqrt(d)."""
    d = points.shape[1]
    centre = points.mean(axis=0)
    spread = np.linalg.norm(points - centre, axis=1).mean()
    s = math.sqrt(d) / spread
    T = np.eye(d + 1)
    T[:d, :d] *= s
    T[:d, d] = -s * centre
    return T


def _check_not_coplanar(xyz: np.ndarray) -> None:
    spread = np.linalg.svd(xyz - xyz.mean(axis=0), compute_uv=False)
    if spread[0] == 0.0 or spread[2] < COPLANAR_RATIO * spread[0]:
        kind = "collinear or coincident" if spread[0] == 0.0 or spread[1] < COPLANAR_RATIO * spread[0] else "coplanar"
        raise ValueError(
            f"xyz: the calibration points are {kind} (principal spreads {spread[0]:.3g}, {spread[1]:.3g}, "
            f"{spread[2]:.3g} m); the 11-coefficient DLT needs a 3-D object, e.g. a checkerboard at "
            "two or more poses")


def dlt_calibrate(xyz, uv) -> tuple[np.ndarray, float]:
    """The 11 DLT coefficients of one camera from known points.

    xyz: (n, 3) world points [m], n >= 6, not coplanar; uv: (n, 2) their
    pixels (bottom-left origin). Returns ``(L, rmse_px)`` where ``rmse_px`` is
    the reprojection RMSE of the fit: sqrt(mean(du^2 + dv^2)) over the n points
    (per-point Euclidean, pixels).

    Method: Hartley-normalised homogeneous linear least squares (the SVD
    solution of the 2n x 12 system), then de-normalised.
    """
    xyz = _points("xyz", xyz, 3)
    uv = _points("uv", uv, 2)
    if xyz.shape[0] != uv.shape[0]:
        raise ValueError(f"xyz has {xyz.shape[0]} points but uv has {uv.shape[0]}")
    n = xyz.shape[0]
    if n < 6:
        raise ValueError(f"dlt_calibrate needs at least 6 points (11 unknowns), got {n}")
    _check_not_coplanar(xyz)
    T3, T2 = _similarity(xyz), _similarity(uv)
    Xn = np.c_[xyz, np.ones(n)] @ T3.T  # (n, 4) homogeneous, normalised
    un = np.c_[uv, np.ones(n)] @ T2.T  # (n, 3)
    A = np.zeros((2 * n, 12))
    A[0::2, 0:4] = Xn
    A[0::2, 8:12] = -un[:, :1] * Xn
    A[1::2, 4:8] = Xn
    A[1::2, 8:12] = -un[:, 1:2] * Xn
    _, s, vt = np.linalg.svd(A, full_matrices=False)
    if s[-2] <= 1e-10 * s[0]:
        raise ValueError("xyz/uv: the calibration system is degenerate (no unique camera fits these points)")
    P = np.linalg.solve(T2, vt[-1].reshape(3, 4) @ T3)
    L = matrix_to_dlt(P)
    err = dlt_project(L, xyz) - uv
    rmse_px = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
    return L, rmse_px


def dlt_project(L, xyz) -> np.ndarray:
    """Pixels (u, v) (bottom-left origin) of world points ``xyz`` [m], shape (..., 3) -> (..., 2).

    NaN points project to NaN.
    """
    L = _coefficients("L", L)
    xyz = np.asarray(xyz, dtype=np.float64)
    if xyz.shape[-1:] != (3,):
        raise ValueError(f"xyz must have shape (..., 3), got {xyz.shape}")
    X, Y, Z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    w = L[8] * X + L[9] * Y + L[10] * Z + 1.0
    u = (L[0] * X + L[1] * Y + L[2] * Z + L[3]) / w
    v = (L[4] * X + L[5] * Y + L[6] * Z + L[7]) / w
    return np.stack([u, v], axis=-1)


def _camera_stack(Ls) -> np.ndarray:
    Ls = np.asarray(Ls, dtype=np.float64)
    if Ls.ndim != 2 or Ls.shape[1] != 11:
        raise ValueError(f"Ls must have shape (n_cameras, 11), got {Ls.shape} "
                         "(a DLTdv coefficient file is 11 x n_cameras: transpose it, or use read_dlt_coefficients)")
    if Ls.shape[0] < 2:
        raise ValueError(f"triangulation needs at least 2 cameras, got {Ls.shape[0]}")
    if not np.all(np.isfinite(Ls)):
        raise ValueError("Ls has a non-finite DLT coefficient")
    return Ls


def triangulate(Ls, uvs) -> tuple[np.ndarray, np.ndarray]:
    """World points [m] from pixels in several cameras, vectorised over frames.

    Ls: (K, 11) DLT coefficients; uvs: (K, N, 2) pixels (bottom-left origin),
    or (K, 2) for one point. NaN marks a camera that did not see the point.
    Each camera that saw it adds the two linear DLT equations; the least-
    squares solution is refined twice, dividing each camera's equations by
    its projective depth (L9 X + L10 Y + L11 Z + 1) at the previous estimate,
    so that the residuals are pixels.

    Returns ``(xyz, residual)``: xyz (N, 3) [m] and residual (N,) [px], the
    RMS over the cameras used of the per-point Euclidean reprojection error.
    Both are NaN for frames seen by fewer than 2 cameras.
    """
    Ls = _camera_stack(Ls)
    uvs = np.asarray(uvs, dtype=np.float64)
    single = uvs.ndim == 2
    if single:
        uvs = uvs[:, None, :]
    K = Ls.shape[0]
    if uvs.ndim != 3 or uvs.shape[0] != K or uvs.shape[2] != 2:
        raise ValueError(f"uvs must have shape ({K}, n_frames, 2) for {K} cameras, got {uvs.shape}")
    if np.any(np.isinf(uvs)):
        raise ValueError("uvs has an infinite pixel coordinate (use NaN for a missing view)")
    seen = np.all(np.isfinite(uvs), axis=2)  # (K, N)
    ok = seen.sum(axis=0) >= 2
    N = uvs.shape[1]
    xyz = np.full((N, 3), np.nan)
    residual = np.full(N, np.nan)
    if np.any(ok):
        uv = np.where(seen[..., None], uvs, 0.0)[:, ok, :]  # (K, M, 2)
        m = seen[:, ok].astype(np.float64)  # (K, M)
        u, v = uv[..., 0][..., None], uv[..., 1][..., None]
        Lk = Ls[:, None, :]
        rows_u = Lk[..., 0:3] - u * Lk[..., 8:11]  # (K, M, 3)
        rows_v = Lk[..., 4:7] - v * Lk[..., 8:11]
        rhs_u = u[..., 0] - Ls[:, None, 3]
        rhs_v = v[..., 0] - Ls[:, None, 7]
        A0 = np.concatenate([rows_u, rows_v], axis=0).transpose(1, 0, 2)  # (M, 2K, 3)
        b0 = np.concatenate([rhs_u, rhs_v], axis=0).T  # (M, 2K)
        mask = np.concatenate([m, m], axis=0).T  # (M, 2K)
        weight = mask
        for _ in range(3):  # plain solve, then two reweighted passes
            A = A0 * weight[..., None]
            b = b0 * weight
            q, r = np.linalg.qr(A)
            sol = np.linalg.solve(r, np.einsum("mki,mk->mi", q, b)[..., None])[..., 0]
            depth = sol @ Ls[:, 8:11].T + 1.0  # (M, K)
            weight = mask / np.abs(np.concatenate([depth, depth], axis=1))
        xyz[ok] = sol
        err = np.stack([dlt_project(Ls[k], sol) for k in range(K)])  # (K, M, 2)
        err2 = np.sum((err - uv) ** 2, axis=2) * m
        residual[ok] = np.sqrt(err2.sum(axis=0) / m.sum(axis=0))
    if single:
        return xyz[0], residual[0]
    return xyz, residual


# --------------------------------------------------------------------------- smoothing


class Smoothed(NamedTuple):
    """Result of :func:`smooth`: ``values`` (units of y) and ``rates`` (units of y per second)."""

    values: np.ndarray
    rates: np.ndarray


def _frame_numbers(t) -> tuple[np.ndarray, np.ndarray, float]:
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"t must be a 1-D array of at least 2 times [s], got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"t has a non-finite time at index {int(np.flatnonzero(~np.isfinite(t))[0])}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        raise ValueError(f"t must be strictly increasing (index {int(np.flatnonzero(steps <= 0)[0]) + 1})")
    dt = float(np.median(steps))
    return t, (t - t[0]) / dt, dt


def _runs(frames: np.ndarray, ok: np.ndarray, max_gap: int) -> list[np.ndarray]:
    """Indices of the valid samples, split where more than ``max_gap`` frames are missing."""
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return []
    cut = np.flatnonzero(np.diff(frames[idx]) > max_gap + 1.5) + 1
    return [r for r in np.split(idx, cut) if r.size >= MIN_RUN_FRAMES]


def smooth(t, y, *, max_gap: int = MAX_GAP_FRAMES) -> Smoothed:
    """GCV smoothing spline of a time series and its time derivative.

    t: (N,) strictly increasing times [s] (frames); y: (N,) or (N, ...) values,
    NaN where a sample is missing (a row counts as missing if any of its
    components is NaN). Each component gets its own cubic smoothing spline
    (``scipy.interpolate.make_smoothing_spline``, parameter by GCV), fitted in
    frame units ``(t - t[0]) / dt`` with dt the median frame interval: with t
    in seconds the GCV choice over-smooths. ``rates`` is dy/dt in units of y
    per second.

    Gaps of at most ``max_gap`` consecutive missing frames (default 3) are
    bridged by the spline; a longer gap splits the series into runs that are
    fitted separately, and the gap stays NaN. Runs of fewer than 5 frames, and
    frames before the first or after the last valid sample, are NaN too (no
    extrapolation).
    """
    t, frames, dt = _frame_numbers(t)
    y = np.asarray(y, dtype=np.float64)
    if y.shape[:1] != t.shape:
        raise ValueError(f"y must have {t.size} rows (one per time), got shape {y.shape}")
    if isinstance(max_gap, bool) or not isinstance(max_gap, (int, np.integer)) or max_gap < 0:
        raise ValueError(f"max_gap must be an integer >= 0 [frames], got {max_gap!r}")
    if np.any(np.isinf(y)):
        raise ValueError("y has an infinite value (use NaN for a missing sample)")
    flat = y.reshape(t.size, -1)
    ok = np.all(np.isfinite(flat), axis=1)
    values = np.full_like(flat, np.nan)
    rates = np.full_like(flat, np.nan)
    for run in _runs(frames, ok, int(max_gap)):
        span = slice(run[0], run[-1] + 1)
        for c in range(flat.shape[1]):
            spline = make_smoothing_spline(frames[run], flat[run, c])
            values[span, c] = spline(frames[span])
            rates[span, c] = spline(frames[span], 1) / dt
    return Smoothed(values.reshape(y.shape), rates.reshape(y.shape))


# --------------------------------------------------------------------------- flight plane and angles


@dataclass(frozen=True)
class VerticalPlane:
    """The vertical flight plane: x' along ``axis_xy`` from ``origin_xy``, z unchanged."""

    origin_xy: np.ndarray  # (2,) world (x, y) [m] of the first frame
    axis_xy: np.ndarray  # (2,) unit horizontal direction of x' (world x, y)

    def apply(self, points) -> np.ndarray:
        """World points (..., 3) -> (..., 3) = (x', y', z) [m]; y' is the lateral offset (left of x')."""
        p = np.asarray(points, dtype=np.float64)
        if p.shape[-1:] != (3,):
            raise ValueError(f"points must have shape (..., 3), got {p.shape}")
        d = p[..., :2] - self.origin_xy
        ax, ay = self.axis_xy
        return np.stack([d[..., 0] * ax + d[..., 1] * ay, -d[..., 0] * ay + d[..., 1] * ax, p[..., 2]], axis=-1)

    def signed_horizontal(self, vectors) -> np.ndarray:
        """Horizontal length sqrt(dx^2 + dy^2) of vectors (..., 3), negative when pointing backwards along x'."""
        v = np.asarray(vectors, dtype=np.float64)
        length = np.hypot(v[..., 0], v[..., 1])
        along = v[..., 0] * self.axis_xy[0] + v[..., 1] * self.axis_xy[1]
        return np.where(along < 0.0, -length, length)


def to_vertical_plane(root) -> tuple[np.ndarray, VerticalPlane]:
    """Put a 3-D track (N, 3) [m] into the model's vertical x'-z plane.

    x' is the principal horizontal direction of the track (PCA of its x, y),
    signed so that x' increases from the first to the last valid frame; the
    origin is the first valid frame's (x, y); z is unchanged (vertical).
    NaN rows are ignored for the fit and stay NaN. Returns
    ``(plane_points, plane)``: (N, 3) = (x', y', z) with y' the lateral
    offset, and the :class:`VerticalPlane`, whose ``apply`` transforms other
    points (leading and trailing edge) the same way.
    """
    root = _points("root", root, 3, allow_nan=True)
    good = root[np.all(np.isfinite(root), axis=1)]
    if good.shape[0] < 2:
        raise ValueError(f"root: needs at least 2 valid frames to find the flight direction, got {good.shape[0]}")
    xy = good[:, :2]
    centred = xy - xy.mean(axis=0)
    evals, evecs = np.linalg.eigh(centred.T @ centred / xy.shape[0])
    if evals[-1] <= 1e-12:
        raise ValueError("root: the track has no horizontal motion, so x' (the flight direction) is undefined")
    axis = evecs[:, -1]
    if np.dot(xy[-1] - xy[0], axis) < 0:
        axis = -axis
    plane = VerticalPlane(origin_xy=xy[0].copy(), axis_xy=axis / np.linalg.norm(axis))
    return plane.apply(root), plane


def _wing_angle(plane: VerticalPlane, chord: np.ndarray) -> np.ndarray:
    """Eq. 1: theta = atan2(dz, horizontal length) of the chord lead - trail [rad]."""
    return wrap_to_pi(np.arctan2(chord[:, 2], plane.signed_horizontal(chord)))


def _flight_path_angle(t, plane: VerticalPlane, root: np.ndarray, method: str, max_gap: int) -> np.ndarray:
    """Eq. 2: phi = atan2(v_z, horizontal speed) of the wing root [rad]."""
    if method == "spline":
        vel = smooth(t, root, max_gap=max_gap).rates
    elif method == "backward":
        vel = np.full_like(root, np.nan)
        vel[1:] = np.diff(root, axis=0)  # frame i uses i - 1 (Eq. 2); the scale does not matter to atan2
        vel[0] = vel[1]  # the first frame takes the forward difference root[1] - root[0]
    else:
        raise ValueError(f"phi_method must be 'spline' or 'backward', got {method!r}")
    return wrap_to_pi(np.arctan2(vel[:, 2], plane.signed_horizontal(vel)))


def flight_angles(
    t, root, lead, trail, *,
    phi_method: str = "spline",
    theta_method: str = "spline",
    plane: VerticalPlane | None = None,
    max_gap: int = MAX_GAP_FRAMES,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wing angle theta, flight-path angle phi and angle of attack alpha [rad] (Eqs. 1-3).

    t: (N,) times [s]; root, lead, trail: (N, 3) world points [m] (z up),
    NaN where not triangulated.

    * theta (Eq. 1) = atan2(z_lead - z_trail, h) for the chord lead - trail,
      with ``theta_method="spline"`` (default) after smoothing the chord vector
      with :func:`smooth` (the paper smooths the wing angle series), or per
      frame on the given points with ``"raw"``.
    * phi (Eq. 2) = atan2(v_z, h) of the wing root's velocity: by default from
      the GCV spline of the root (``phi_method="spline"``); with ``"backward"``
      the paper's frame difference root(i) - root(i - 1), where the first frame
      takes the forward difference root(1) - root(0) (so phi[0] == phi[1]).
    * alpha (Eq. 3) = theta - phi.

    h is the horizontal length sqrt(dx^2 + dy^2) of the vector, as printed in
    Eqs. 1-2, but negative when the vector points backwards along the flight
    direction x' (``plane``, default ``to_vertical_plane(root)``); without that
    sign atan2 could only return angles in [-pi/2, pi/2], not the paper's
    (-pi, pi]. All three are wrapped into (-pi, pi]. NaN where the inputs are
    missing (see :func:`smooth` for the gaps the splines bridge).
    """
    root = _points("root", root, 3, allow_nan=True)
    lead = _points("lead", lead, 3, allow_nan=True)
    trail = _points("trail", trail, 3, allow_nan=True)
    t, _, _ = _frame_numbers(t)
    if not (root.shape[0] == lead.shape[0] == trail.shape[0] == t.size):
        raise ValueError(f"t, root, lead and trail must have the same number of frames, got "
                         f"{t.size}, {root.shape[0]}, {lead.shape[0]}, {trail.shape[0]}")
    if plane is None:
        plane = to_vertical_plane(root)[1]
    chord = lead - trail
    if theta_method == "spline":
        chord = smooth(t, chord, max_gap=max_gap).values
    elif theta_method != "raw":
        raise ValueError(f"theta_method must be 'spline' or 'raw', got {theta_method!r}")
    theta = _wing_angle(plane, chord)
    phi = _flight_path_angle(t, plane, root, phi_method, max_gap)
    return theta, phi, wrap_to_pi(theta - phi)


# --------------------------------------------------------------------------- the whole reconstruction


@dataclass(frozen=True)
class FlightReport:
    """What :func:`reconstruct_flight` kept: frame indices into the input arrays."""

    n_frames: int  # frames given
    first: int  # first frame kept (index)
    last: int  # last frame kept (index, inclusive)
    lateral_rms_m: float  # RMS of y', the smoothed root's distance from the x'-z plane [m]

    @property
    def n_usable(self) -> int:
        return self.last - self.first + 1


def _longest_run(ok: np.ndarray) -> tuple[int, int]:
    best, start, best_len = (0, -1), None, 0
    for i, good in enumerate(np.append(ok, False)):
        if good and start is None:
            start = i
        elif not good and start is not None:
            if i - start > best_len:
                best, best_len = (start, i - 1), i - start
            start = None
    return best


def reconstruct_flight(
    t, root, lead, trail, *,
    phi_method: str = "spline",
    theta_method: str = "spline",
    max_gap: int = MAX_GAP_FRAMES,
    source: str = "<memory>",
    comments: tuple[str, ...] = (),
) -> tuple[Flight, FlightReport]:
    """A :class:`~gull_env.flight.Flight` from triangulated root, lead and trail (N, 3) [m].

    x', z are the GCV-smoothed wing root in the vertical flight plane
    (:func:`to_vertical_plane`), theta, phi, alpha come from
    :func:`flight_angles`. The flight keeps the longest run of consecutive
    frames where all of them are defined; its time and x' start at 0 at the
    first kept frame. ValueError if fewer than 4 frames are usable.
    """
    t, _, _ = _frame_numbers(t)
    root = _points("root", root, 3, allow_nan=True)
    root_s = smooth(t, root, max_gap=max_gap).values
    plane_pts, plane = to_vertical_plane(root_s)
    theta, phi, alpha = flight_angles(t, root, lead, trail, phi_method=phi_method, theta_method=theta_method,
                                      plane=plane, max_gap=max_gap)
    ok = np.all(np.isfinite(plane_pts), axis=1) & np.isfinite(theta) & np.isfinite(phi)
    first, last = _longest_run(ok)
    n_usable = last - first + 1
    if n_usable < 4:
        raise ValueError(f"only {max(n_usable, 0)} consecutive frames have root, leading and trailing edge "
                         f"in both cameras (of {t.size}); a flight needs at least 4")
    keep = slice(first, last + 1)
    flight = Flight(
        t=t[keep] - t[first], x=plane_pts[keep, 0] - plane_pts[first, 0], z=plane_pts[keep, 2],
        theta=theta[keep], phi=phi[keep], alpha=alpha[keep], source=source, comments=tuple(comments),
    )
    lateral = float(np.sqrt(np.mean(plane_pts[keep, 1] ** 2)))
    return flight, FlightReport(n_frames=int(t.size), first=int(first), last=int(last), lateral_rms_m=lateral)


# --------------------------------------------------------------------------- checkerboard (optional OpenCV)

#: The paper's board: 7 x 10 squares of 9.05 cm, i.e. 6 x 9 inner corners,
#: given as OpenCV's ``patternSize`` (corners per row, corners per column).
PAPER_BOARD_INNER = (9, 6)
PAPER_SQUARE_M = 0.0905
#: Board-to-world rotation for a board standing vertically with its corner
#: rows horizontal: board x -> world x, board y (down the board) -> world -z,
#: board normal (away from the camera) -> world y. World z is then up.
VERTICAL_BOARD = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
#: Board-to-world rotation for a board lying face-up on level ground.
FLAT_BOARD = np.diag([1.0, -1.0, -1.0])
VISION_HINT = 'checkerboard calibration needs OpenCV: pip install "gull-landing[vision]"'


def checkerboard_corners(inner=PAPER_BOARD_INNER, square_m: float = PAPER_SQUARE_M) -> np.ndarray:
    """Inner-corner coordinates [m] of a checkerboard in its own frame, shape (nx * ny, 3).

    ``inner = (nx, ny)`` corners per row and per column (OpenCV's
    ``patternSize``); corner k = (k % nx, k // nx) * square_m with z = 0, the
    order in which ``cv2.findChessboardCorners`` returns them. The paper's
    board (7 x 10 squares of 9.05 cm) is the default: 54 corners.
    """
    try:
        nx, ny = (int(v) for v in inner)
    except (TypeError, ValueError):
        raise ValueError(f"inner must be a pair (corners per row, corners per column), got {inner!r}") from None
    if nx < 2 or ny < 2 or tuple(inner) != (nx, ny):
        raise ValueError(f"inner must be two integers >= 2, got {inner!r}")
    if not (isinstance(square_m, (int, float)) and math.isfinite(square_m) and square_m > 0):
        raise ValueError(f"square_m must be > 0 [m], got {square_m!r}")
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    return np.stack([i.ravel() * square_m, j.ravel() * square_m, np.zeros(nx * ny)], axis=1)


def _import_cv2():
    try:
        import cv2  # noqa: PLC0415 (optional dependency, imported lazily)
    except ImportError:
        raise ImportError(VISION_HINT) from None
    return cv2


class CheckerboardCalibration(NamedTuple):
    """Result of :func:`calibrate_checkerboard`."""

    L: np.ndarray  # (2, 11) DLT coefficients, bottom-left pixel origin, world z up
    rms_px: np.ndarray  # (2,) OpenCV's reprojection RMS per camera (with its lens distortion) [px]
    n_pairs: int  # image pairs where both cameras found the board


def calibrate_checkerboard(
    image_pairs, *,
    inner=PAPER_BOARD_INNER,
    square_m: float = PAPER_SQUARE_M,
    reference: int = 0,
    board_to_world=VERTICAL_BOARD,
) -> CheckerboardCalibration:
    """DLT coefficients of two cameras from checkerboard pictures (needs ``[vision]``).

    image_pairs: sequence of (camera-1 image, camera-2 image) paths, each pair
    showing the board in one pose to both cameras (at least 3 poses). OpenCV
    finds the corners and calibrates each camera (intrinsics, distortion,
    board pose per image).

    The **world frame is the board at pair ``reference``**: origin at its
    first inner corner, axes ``board_to_world @ board axes``. World z must be
    vertical, so either stand the reference board vertically with its corner
    rows level (the default :data:`VERTICAL_BOARD`), lay it face-up on level
    ground (:data:`FLAT_BOARD`), or pass the rotation that makes z vertical
    for your pose. Both cameras must see the reference board the same way up,
    so that OpenCV numbers its corners from the same physical corner (checked:
    ValueError otherwise). The DLT is linear: OpenCV's distortion terms are
    not in L, and ``rms_px`` is OpenCV's own RMS (with distortion).
    """
    cv2 = _import_cv2()
    B = np.asarray(board_to_world, dtype=np.float64)
    if B.shape != (3, 3) or not np.allclose(B @ B.T, np.eye(3), atol=1e-6) or np.linalg.det(B) < 0:
        raise ValueError("board_to_world must be a 3x3 rotation matrix (orthonormal, det +1)")
    corners = checkerboard_corners(inner, square_m).astype(np.float32)
    pattern = tuple(int(v) for v in inner)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
    found: list[list[np.ndarray]] = []
    kept: list[int] = []
    sizes: list = [None, None]
    for k, pair in enumerate(image_pairs):
        if len(pair) != 2:
            raise ValueError(f"image_pairs[{k}] must be (camera-1 image, camera-2 image), got {pair!r}")
        views = []
        for cam, path in enumerate(pair):
            img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
            if img is None:
                raise ValueError(f"{path}: cannot read this image")
            if sizes[cam] is None:
                sizes[cam] = img.shape[::-1]  # (width, height)
            elif img.shape[::-1] != sizes[cam]:
                raise ValueError(f"{path}: image size {img.shape[::-1]} differs from camera {cam + 1}'s first image")
            ok, pts = cv2.findChessboardCorners(img, pattern)
            if not ok:
                break
            views.append(cv2.cornerSubPix(img, pts, (5, 5), (-1, -1), crit).reshape(-1, 2).astype(np.float64))
        if len(views) == 2:
            found.append(views)
            kept.append(k)
    if reference not in kept:
        raise ValueError(f"image_pairs[{reference}] (the reference pose) must show the whole board to both cameras")
    if len(kept) < 3:
        raise ValueError(f"only {len(kept)} image pairs show the whole board to both cameras; use at least 3")
    r = kept.index(reference)
    Ls, rms = [], []
    for cam in range(2):
        img_pts = [views[cam].astype(np.float32) for views in found]
        err, K, _dist, rvecs, tvecs = cv2.calibrateCamera([corners] * len(img_pts), img_pts, sizes[cam], None, None)
        R, _ = cv2.Rodrigues(rvecs[r])
        P = K @ np.c_[R @ B.T, np.asarray(tvecs[r], dtype=np.float64).reshape(3)]
        flip = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, float(sizes[cam][1])], [0.0, 0.0, 1.0]])
        Ls.append(matrix_to_dlt(flip @ P))
        rms.append(float(err))
    Ls = np.array(Ls)
    # both cameras must put the reference corners where the board is: catches a flipped corner order
    uv = np.stack([found[r][cam] * [1.0, -1.0] + [0.0, float(sizes[cam][1])] for cam in range(2)])
    xyz, _ = triangulate(Ls, uv)
    miss = float(np.nanmean(np.linalg.norm(xyz - corners.astype(np.float64) @ B.T, axis=1)))
    if not miss < 0.5 * square_m:
        raise ValueError(f"image_pairs[{reference}]: the two cameras disagree on the reference board by "
                         f"{miss:.3f} m on average; they must see it the same way up (same first corner)")
    return CheckerboardCalibration(L=Ls, rms_px=np.array(rms), n_pairs=len(kept))
