"""Checkerboard calibration of two cameras with OpenCV (optional extra [vision])."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .dlt import matrix_to_dlt, triangulate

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
        raise ValueError(
            f"inner must be a pair (corners per row, corners per column), got {inner!r}"
        ) from None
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
    image_pairs,
    *,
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
    found, kept, sizes = _find_corners(cv2, image_pairs, tuple(int(v) for v in inner))
    if reference not in kept:
        raise ValueError(
            f"image_pairs[{reference}] (the reference pose) must show the whole board to both cameras"
        )
    if len(kept) < 3:
        raise ValueError(f"only {len(kept)} image pairs show the whole board to both cameras; use at least 3")
    r = kept.index(reference)
    Ls, rms = [], []
    for cam in range(2):
        img_pts = [views[cam].astype(np.float32) for views in found]
        err, K, _dist, rvecs, tvecs = cv2.calibrateCamera(
            [corners] * len(img_pts), img_pts, sizes[cam], None, None
        )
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
        raise ValueError(
            f"image_pairs[{reference}]: the two cameras disagree on the reference board by "
            f"{miss:.3f} m on average; they must see it the same way up (same first corner)"
        )
    return CheckerboardCalibration(L=Ls, rms_px=np.array(rms), n_pairs=len(kept))


def _find_corners(cv2, image_pairs, pattern) -> tuple[list[list[np.ndarray]], list[int], list]:
    """Sub-pixel corners of every pair whose two images both show the whole board.

    Returns (corners per kept pair and camera, indices of the kept pairs, image size per camera).
    """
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
                raise ValueError(
                    f"{path}: image size {img.shape[::-1]} differs from camera {cam + 1}'s first image"
                )
            ok, pts = cv2.findChessboardCorners(img, pattern)
            if not ok:
                break
            views.append(cv2.cornerSubPix(img, pts, (5, 5), (-1, -1), crit).reshape(-1, 2).astype(np.float64))
        if len(views) == 2:
            found.append(views)
            kept.append(k)
    return found, kept, sizes
