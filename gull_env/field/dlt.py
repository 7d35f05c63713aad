"""DLT calibration and triangulation (paper Sec. 2.1, steps 1-2); conventions in gull_env.field."""

from __future__ import annotations

import math

import numpy as np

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
        raise ValueError(
            "camera matrix has P[2, 3] = 0 (world origin in the camera's focal plane); "
            "move the world origin to express it as 11 DLT coefficients"
        )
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
        kind = (
            "collinear or coincident"
            if spread[0] == 0.0 or spread[1] < COPLANAR_RATIO * spread[0]
            else "coplanar"
        )
        raise ValueError(
            f"xyz: the calibration points are {kind} (principal spreads {spread[0]:.3g}, {spread[1]:.3g}, "
            f"{spread[2]:.3g} m); the 11-coefficient DLT needs a 3-D object, e.g. a checkerboard at "
            "two or more poses"
        )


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
        raise ValueError(
            f"Ls must have shape (n_cameras, 11), got {Ls.shape} "
            "(a DLTdv coefficient file is 11 x n_cameras: transpose it, or use read_dlt_coefficients)"
        )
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
