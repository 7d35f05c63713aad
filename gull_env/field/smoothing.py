"""GCV smoothing splines of tracked coordinates (paper Sec. 2.1, step 3)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.interpolate import make_smoothing_spline

#: Longest run of missing frames [frames] that :func:`smooth` bridges by the spline.
MAX_GAP_FRAMES = 3
#: Fewest frames in a run that :func:`smooth` fits (``make_smoothing_spline`` needs 5).
MIN_RUN_FRAMES = 5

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
