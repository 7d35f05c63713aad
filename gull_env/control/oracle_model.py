"""The oracle's model: the env's frames as CasADi expressions (for multiple shooting).

One frame is the env's frame (:func:`gull_env.envs.kernel._frame_kernel`): ``substeps`` RK4 steps
of the core's equations (:func:`gull_env.core.physics.rk4_step`, written again here in CasADi
symbols, operation for operation), alpha sampled at every RK4 stage as the kernel's
``_alpha_at`` gives it (held command, first-order wing lag, or integrated rate), the wind held
over the frame. The paper's C_l, C_d are piecewise linear in alpha (kinks at 0, +-pi/8, +-pi/2):
the smooth frame function rounds the corners (softplus of width ``eps``), the exact one takes
each stage's linear piece as parameters (:mod:`gull_env.control.oracle_solve` chooses them).
The NLP and its events: :mod:`gull_env.control.oracle_nlp`.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..core.checks import import_extra
from ..core.coefficients import FLAT_PLATE, coefficients_kernel

__all__ = ["casadi", "breakpoints_rad", "piece_table", "frame_functions", "STALL_SHARPNESS_RAD", "OBJECTIVES"]

#: the objectives, each subject to the env's success (min_speed: the speed is what is minimised)
OBJECTIVES = ("min_speed", "stall_distance", "stall_time", "time", "weighted")
#: width [rad] of the sigmoid that stands for "alpha above the stall angle" inside the solve
STALL_SHARPNESS_RAD = 0.02
#: margins that keep the solution strictly inside the event sets, so that the replay agrees
MARGIN_M = 1e-4


def casadi():
    """The casadi module, or MissingExtraError naming the ``oracle`` extra."""
    return import_extra("casadi", "oracle", "gull oracle")


def breakpoints_rad(kp) -> np.ndarray:
    """Kinks of the paper's C_l, C_d strictly inside [alpha_low_rad, alpha_high_rad] (none: flat plate)."""
    if int(kp.model) == FLAT_PLATE:
        return np.zeros(0)
    a_s, half = kp.alpha_stall_rad, 0.5 * math.pi
    kinks = np.array([-math.pi + a_s, -half, -a_s, 0.0, a_s, half, math.pi - a_s])
    lo, hi = _alpha_range(kp)
    return kinks[(kinks > lo) & (kinks < hi)]


def _alpha_range(kp) -> tuple[float, float]:
    return float(kp.alpha_low_rad), float(kp.alpha_high_rad)


def piece_table(kp) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(edges (P+1,), C_l and C_d at the edges): the linear pieces of the coefficients on the alpha range."""
    lo, hi = _alpha_range(kp)
    edges = np.concatenate([[lo], breakpoints_rad(kp), [hi]])
    vals = np.array([_cl_cd(kp, a) for a in edges])
    return edges, vals[:, 0], vals[:, 1]


def _cl_cd(kp, alpha: float) -> tuple[float, float]:
    return coefficients_kernel(
        int(kp.model), float(alpha), kp.cl_max, kp.cd_max, kp.alpha_stall_rad, kp.cd_parasitic
    )


def _smooth_coefficients(ca, kp, eps: float):
    """Function alpha -> (C_l, C_d): the piecewise-linear model with corners rounded over ``eps`` rad."""
    a = ca.SX.sym("a")
    if int(kp.model) == FLAT_PLATE:
        s = ca.sin(a)
        return ca.Function("coef", [a], [2.0 * s * ca.cos(a), 2.0 * s * s + kp.cd_parasitic])
    edges, cl, cd = piece_table(kp)
    out = []
    for v in (cl, cd):
        slopes = np.diff(v) / np.diff(edges)
        expr = v[0] + slopes[0] * (a - edges[0])
        for j in range(1, slopes.size):  # softplus corner: 0.5 (x + sqrt(x^2 + eps^2))
            x = a - edges[j]
            expr += (slopes[j] - slopes[j - 1]) * 0.5 * (x + ca.sqrt(x * x + eps * eps))
        out.append(expr)
    return ca.Function("coef", [a], out)


def _alpha_at(ca, kp, a0, cmd, tau):
    """The kernel's _alpha_at in symbols (rate mode without its clip: the frame ends are bounded)."""
    if kp.rate_mode == 0:
        if kp.wing_lag_s > 0.0:
            return cmd + (a0 - cmd) * math.exp(-tau / kp.wing_lag_s)
        return cmd
    return a0 + cmd * tau


def _accel(vx, vz, wx, wz, cl, cd, kp, ca):
    ux, uz = vx - wx, vz - wz
    speed = ca.sqrt(ux * ux + uz * uz)
    k = kp.k_per_m
    return -k * speed * (cd * ux + cl * uz), k * speed * (cl * ux - cd * uz) - kp.g_mps2


def _rk4(ca, kp, s, h, coef, w):
    """One RK4 step of the core (physics.rk4_step) with coefficients (start, mid, end) ``coef``."""
    x, z, vx, vz = s
    wx, wz = w
    (cls, cds), (clm, cdm), (cle, cde) = coef
    a1x, a1z = _accel(vx, vz, wx, wz, cls, cds, kp, ca)
    v2x, v2z = vx + 0.5 * h * a1x, vz + 0.5 * h * a1z
    a2x, a2z = _accel(v2x, v2z, wx, wz, clm, cdm, kp, ca)
    v3x, v3z = vx + 0.5 * h * a2x, vz + 0.5 * h * a2z
    a3x, a3z = _accel(v3x, v3z, wx, wz, clm, cdm, kp, ca)
    v4x, v4z = vx + h * a3x, vz + h * a3z
    a4x, a4z = _accel(v4x, v4z, wx, wz, cle, cde, kp, ca)
    c = h / 6.0
    return (
        x + c * (vx + 2.0 * v2x + 2.0 * v3x + v4x),
        z + c * (vz + 2.0 * v2z + 2.0 * v3z + v4z),
        vx + c * (a1x + 2.0 * a2x + 2.0 * a3x + a4x),
        vz + c * (a1z + 2.0 * a2z + 2.0 * a3z + a4z),
    )


def held(kp) -> bool:
    """True if alpha is the command all frame (one coefficient evaluation per frame, as the kernel)."""
    return kp.rate_mode == 0 and kp.wing_lag_s <= 0.0


def stages_per_frame(kp) -> int:
    return 1 if held(kp) else 3 * int(kp.substeps)


def _frame_function(ca, kp, coef_of):
    """Function (s4, a0, cmd, w2, modes) -> (s4 end, alpha end, sub-step points (4, n+1), stage alphas).

    ``coef_of(alpha, j, modes)``: (C_l, C_d) of stage j; ``modes`` (4, stages) are the exact
    pieces' (c_l0, c_l1, c_d0, c_d1) (unused by the smooth model).
    """
    n_sub, h = int(kp.substeps), kp.frame_dt_s / int(kp.substeps)
    s0, a0, cmd, w = ca.SX.sym("s", 4), ca.SX.sym("a0"), ca.SX.sym("u"), ca.SX.sym("w", 2)
    modes = ca.SX.sym("m", 4, stages_per_frame(kp))
    s, points, alphas = [s0[i] for i in range(4)], [s0], []
    for j in range(n_sub):
        taus = (j * h, j * h + 0.5 * h, j * h + h)
        al = ([cmd] if j == 0 else []) if held(kp) else [_alpha_at(ca, kp, a0, cmd, t) for t in taus]
        alphas += al
        if held(kp):
            c = coef_of(cmd, 0, modes)
            coef = (c, c, c)
        else:
            coef = tuple(coef_of(al[m], 3 * j + m, modes) for m in range(3))
        s = list(_rk4(ca, kp, s, h, coef, (w[0], w[1])))
        points.append(ca.vertcat(*s))
    a_end = _alpha_at(ca, kp, a0, cmd, kp.frame_dt_s)
    return ca.Function(
        "frame", [s0, a0, cmd, w, modes], [ca.vertcat(*s), a_end, ca.horzcat(*points), ca.vertcat(*alphas)]
    )


@functools.lru_cache(maxsize=8)
def frame_functions(kp, eps: float):
    """(smooth frame Function, exact frame Function) of the env's scalars ``kp`` (a KernelParams)."""
    ca = casadi()
    smooth = _smooth_coefficients(ca, kp, eps)

    def smooth_of(a, j, modes):
        return smooth(a)

    def exact_of(a, j, modes):
        return modes[0, j] + modes[1, j] * a, modes[2, j] + modes[3, j] * a

    return _frame_function(ca, kp, smooth_of), _frame_function(ca, kp, exact_of)
