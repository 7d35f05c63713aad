"""The flight plane and the angles theta, phi, alpha of Eqs. 1-3 (paper Sec. 2.1, step 4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dlt import _points
from .smoothing import MAX_GAP_FRAMES, _frame_numbers, smooth


def wrap_to_pi(a):
    """Wrap angles [rad] into (-pi, pi]; NaN stays NaN.

    The same formula as the numba ``gull_env.core.coefficients.wrap_angle``, for arrays.
    """
    a = np.asarray(a, dtype=np.float64)
    return a - 2.0 * np.pi * np.ceil((a - np.pi) / (2.0 * np.pi))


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
        return np.stack(
            [d[..., 0] * ax + d[..., 1] * ay, -d[..., 0] * ay + d[..., 1] * ax, p[..., 2]], axis=-1
        )

    def signed_horizontal(self, vectors) -> np.ndarray:
        """Horizontal length sqrt(dx^2 + dy^2) of vectors (..., 3); negative when pointing back along x'."""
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
        raise ValueError(
            f"root: needs at least 2 valid frames to find the flight direction, got {good.shape[0]}"
        )
    xy = good[:, :2]
    centred = xy - xy.mean(axis=0)
    evals, evecs = np.linalg.eigh(centred.T @ centred / xy.shape[0])
    if evals[-1] <= 1e-12:
        raise ValueError(
            "root: the track has no horizontal motion, so x' (the flight direction) is undefined"
        )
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
    t,
    root,
    lead,
    trail,
    *,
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
        raise ValueError(
            f"t, root, lead and trail must have the same number of frames, got "
            f"{t.size}, {root.shape[0]}, {lead.shape[0]}, {trail.shape[0]}"
        )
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
