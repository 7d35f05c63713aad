"""Wind of a GullLanding episode: a steady part, a 1 - cos gust and Dryden turbulence.

Plain numpy; the randomness comes from the caller's generator. The wind is held
over each control frame (sampled at the frame's start).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["TURBULENCE_LEVELS", "dryden_parameters", "gust_profile", "advance_turbulence", "frame_wind"]

#: MIL-F-8785C low-altitude turbulence: the wind speed at 20 ft [kt] of each intensity
_W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
TURBULENCE_LEVELS = tuple(_W20_KT)
_KT = 0.514444  # [m/s per knot]
_FT = 0.3048  # [m per foot]
_FLOOR_FT = 10.0  # MIL-F-8785C's low-altitude model is not defined below 10 ft


def dryden_parameters(level: str, height_m: float) -> tuple[float, float, float, float]:
    """(sigma_u, sigma_w [m/s], L_u, L_w [m]) of MIL-F-8785C at ``height_m`` (floored at 10 ft)."""
    h_ft = max(height_m / _FT, _FLOOR_FT)
    sigma_w = 0.1 * _W20_KT[level] * _KT
    s = 0.177 + 0.000823 * h_ft
    return sigma_w / s**0.4, sigma_w, h_ft / s**1.2 * _FT, h_ft * _FT


def gust_profile(cfg, t):
    """Discrete 1 - cos gust added to w_x' [m/s] at time(s) t [s] (``cfg``: a LandingConfig)."""
    u = (np.asarray(t) - cfg.gust_start_s) / cfg.gust_length_s
    return np.where((u >= 0.0) & (u <= 1.0), 0.5 * cfg.gust_mps * (1.0 - np.cos(2.0 * math.pi * u)), 0.0)


def advance_turbulence(cfg, turb: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """One frame of first-order Dryden filters (exact AR(1) discretisation).

    The longitudinal filter is Dryden's; the vertical one is approximated by a
    first-order filter with Dryden's L_w and sigma_w. ``noise`` ~ N(0, 1), (..., 2).
    """
    su, sw, lu, lw = cfg.dryden()
    v_ref = math.hypot(*cfg.v0_mps)
    a = np.exp(-v_ref * cfg.frame_dt_s / np.array([lu, lw]))
    return a * turb + np.array([su, sw]) * np.sqrt(1.0 - a * a) * noise


def frame_wind(cfg, t, offset, turb):
    """Wind (w_x', w_z) [m/s] held over the frame that starts at time t."""
    w = np.array(offset, dtype=np.float64, copy=True)
    if cfg.gust_mps != 0.0:
        w[..., 0] += gust_profile(cfg, t)
    if cfg.turbulence is not None:
        w += turb
    return w
