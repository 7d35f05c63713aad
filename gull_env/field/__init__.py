"""Field pipeline, paper Sec. 2.1: 2-D tracks from two cameras -> 3-D -> theta, phi, alpha.

Modules: :mod:`.dlt` (calibration, triangulation), :mod:`.smoothing` (GCV splines),
:mod:`.angles` (the flight plane and Eqs. 1-3), :mod:`.tracks_to_flight` (the whole
pipeline), :mod:`.checkerboard` (OpenCV calibration, optional), :mod:`.track_files`
(UMATracker / DLTdv readers and writers) and :mod:`.cli` (``gull track``).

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
  works in it; :mod:`gull_env.field.track_files` converts files whose y-origin is at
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

from .angles import VerticalPlane, flight_angles, to_vertical_plane, wrap_to_pi
from .checkerboard import (
    FLAT_BOARD,
    PAPER_BOARD_INNER,
    PAPER_SQUARE_M,
    VERTICAL_BOARD,
    VISION_HINT,
    CheckerboardCalibration,
    calibrate_checkerboard,
    checkerboard_corners,
)
from .dlt import dlt_calibrate, dlt_project, dlt_to_matrix, flip_dlt_y, matrix_to_dlt, triangulate
from .smoothing import MAX_GAP_FRAMES, MIN_RUN_FRAMES, Smoothed, smooth
from .tracks_to_flight import FlightReport, reconstruct_flight

__all__ = [
    "dlt_calibrate",
    "dlt_project",
    "dlt_to_matrix",
    "matrix_to_dlt",
    "flip_dlt_y",
    "triangulate",
    "smooth",
    "Smoothed",
    "flight_angles",
    "wrap_to_pi",
    "to_vertical_plane",
    "VerticalPlane",
    "reconstruct_flight",
    "FlightReport",
    "checkerboard_corners",
    "calibrate_checkerboard",
    "CheckerboardCalibration",
    "PAPER_BOARD_INNER",
    "PAPER_SQUARE_M",
    "VERTICAL_BOARD",
    "FLAT_BOARD",
    "MAX_GAP_FRAMES",
    "MIN_RUN_FRAMES",
    "VISION_HINT",
]
