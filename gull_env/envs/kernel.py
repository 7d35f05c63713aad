"""The landing kernel: one control frame of every episode in a batch, in one numba call.

Everything a step does to the physics happens in :func:`frame_kernel` (the single
env is a batch of 1). It advances the physics core
(:func:`gull_env.core.physics.rk4_step`) over one frame in sub-steps, finds the
end-of-episode events between sub-steps by linear interpolation, and computes the
weighted reward terms. An episode whose state becomes non-finite ends as ``diverged``
(see :func:`_frame_kernel`). Its scalars are a :class:`KernelParams`, its arrays' columns
are named in :mod:`gull_env.envs.layout`. Resets, wind and randomness are plain
numpy (:mod:`gull_env.envs.batch`, :mod:`gull_env.envs.wind`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..core.coefficients import coefficients_kernel
from ..core.jit import njit
from ..core.physics import rk4_step
from ..core.tiered import tiered
from .events import crossing, perch_or_strike
from .layout import (
    DITCHED,
    DIVERGED,
    FLYING,
    LANDED,
    OBS_AIR_PATH_ANGLE,
    OBS_AIRSPEED,
    OBS_ALPHA,
    OBS_DX,
    OBS_DZ,
    OBS_TIME_LEFT,
    OBS_VX,
    OBS_VZ,
    OUT_OF_BOUNDS,
    OVERSHOT,
    PERCHED,
    R_ACCURACY,
    R_DITCH,
    R_EFFORT,
    R_PROGRESS,
    R_STALL,
    R_SUCCESS,
    R_TOUCHDOWN_SPEED,
    S_ALPHA,
    S_FRAME,
    S_T,
    S_VX,
    S_VZ,
    S_X,
    S_Z,
    SOMERSAULT,
    STRUCK,
    TD_ALPHA,
    TD_MISS,
    TD_OFFSET,
    TD_PATH_ANGLE,
    TD_SPEED,
    TD_SUCCESS,
    TD_TIME,
    TD_VX,
    TD_VZ,
    TIME_LIMIT,
)

__all__ = [
    "KernelParams",
    "KERNEL_PARAMS_DTYPE",
    "kernel_record",
    "frame_kernel",
    "write_obs",
    "write_obs_rows",
    "OBS_MAX",
]

#: the largest magnitude a float32 observation holds (numpy.finfo(numpy.float32).max): a state
#: beyond it, or NaN, has diverged
OBS_MAX = 3.4028234663852886e38


class KernelParams(NamedTuple):
    """The scalars of :func:`frame_kernel` (all float64, so numba sees one tuple type).

    Built by :meth:`gull_env.envs.config.LandingConfig.kernel_params`; flags and counts
    are stored as floats (1.0 / 0.0, whole numbers).
    """

    rate_mode: float  # 0: the action is alpha [rad]; 1: it is d(alpha)/dt [rad/s]
    action_low: float  # the action space's bounds (float32 values): actions are clipped to them
    action_high: float
    alpha_low_rad: float
    alpha_high_rad: float
    max_alpha_rate_radps: float
    wing_lag_s: float  # first-order lag of alpha towards the command ("alpha" mode)
    model: float  # coefficient model code (gull_env.core.coefficients.PAPER / FLAT_PLATE)
    cl_max: float
    cd_max: float
    alpha_stall_rad: float
    cd_parasitic: float  # C_d0, added to C_d
    k_per_m: float  # rho S / (2 M)
    g_mps2: float
    frame_dt_s: float
    substeps: float  # RK4 sub-steps per frame
    capture_radius_m: float
    safe_speed_mps: float
    stall_speed_mps: float
    somersault_terminates: float
    x_back_m: float
    z_max_m: float
    v_max_mps: float
    water_z_m: float
    time_limit_s: float
    max_frames: float
    touchdown_speed_ref_mps: float
    # GullLanding-v1 (the defaults are v0's): rules 0 lands by closest approach to the buoy top
    # within capture_radius_m; rules 1 perches on the top of a buoy body and can strike it
    rules: float = 0.0
    buoy_radius_m: float = 0.0  # half-width of the buoy's body (rules 1)
    perch_radius_m: float = 0.0  # horizontal reach from the top's centre for perching (rules 1)
    observe_airflow: float = 0.0  # 1: the observation adds airspeed and air-relative path angle
    airspeed_max_mps: float = 0.0  # the observed airspeed is clipped to it (its space's bound)


#: the record dtype of KernelParams: the kernel takes its scalars as a 1-element record array, whose
#: numba dispatch costs ~0.4 us a call where the 32-field NamedTuple's costs ~4 us (numba 0.68.1)
KERNEL_PARAMS_DTYPE = np.dtype([(name, np.float64) for name in KernelParams._fields])


def kernel_record(p: KernelParams) -> np.ndarray:
    """``p`` as the kernel's argument: a 1-element record array of KERNEL_PARAMS_DTYPE."""
    return np.array([tuple(p)], dtype=KERNEL_PARAMS_DTYPE)


@njit(cache=True)
def _alpha_at(rate_mode, a0, cmd, lag, lo, hi, tau):
    """Wing angle [rad] a time ``tau`` [s] into the frame."""
    if rate_mode == 0:
        if lag > 0.0:
            return cmd + (a0 - cmd) * math.exp(-tau / lag)
        return cmd
    return min(max(a0 + cmd * tau, lo), hi)


@njit(cache=True, inline="always")
def _finite4(a, b, c, d):
    """True if the four values are finite and, together, within the float32 range of the observation."""
    return abs(a) + abs(b) + abs(c) + abs(d) <= OBS_MAX


@njit(cache=True)
def _zero_non_finite(arr, i):
    """Row ``i`` of ``arr`` with every value outside [-OBS_MAX, OBS_MAX] (or NaN) set to 0."""
    for m in range(arr.shape[1]):
        if not abs(arr[i, m]) <= OBS_MAX:
            arr[i, m] = 0.0


@njit(cache=True)
def _scrub_row(i, state, touchdown, terms, reward, obs):
    """Zero the non-finite values of row ``i`` (a diverged episode) and sum its reward again.

    A frame that diverges ends at the last finite state, so this changes nothing unless the
    frame began from non-finite values (buffers corrupted from outside the env).
    """
    _zero_non_finite(state, i)
    _zero_non_finite(touchdown, i)
    _zero_non_finite(terms, i)
    _zero_non_finite(obs, i)
    r = 0.0
    for m in range(terms.shape[1]):
        r += terms[i, m]
    reward[i] = r


def _frame_kernel(state, buoy, action, wind, params, weights, outcome, touchdown, terms, reward, obs):
    """Advance every environment of the batch by one control frame.

    Parts: (1) the command from the raw action, clipped to the action space; (2) the
    sub-steps, each an RK4 step of the core with alpha sampled at its stages (one
    coefficient evaluation per frame when alpha is held), the stall time, and the
    events on the segment it flew (``p.rules`` 0, GullLanding-v0: landing by closest
    approach; 1, v1: perching on the buoy top or striking its body,
    :func:`~gull_env.envs.events.perch_or_strike`; then ditching, overshoot, leaving the
    region, somersault), the first one interpolated; (3) the time limit; (4) the
    touchdown values (0 while flying; v1's batch adds the path angle and the offset from
    the top); (5) the weighted reward terms and their sum; (6) the observation.

    Divergence: a row whose frame starts from a non-finite state, buoy or wind, or whose
    sub-step gives a non-finite state (or one whose magnitudes sum past OBS_MAX, the float32
    range of the observation),
    ends as ``diverged`` (terminated, with the ditch penalty) at the start of that sub-step,
    its last finite state; values still non-finite then (only after outside corruption of
    the buffers) are reported as 0. Finite episodes never reach these branches.

    Arrays (columns named in :mod:`gull_env.envs.layout`): state (N, STATE_FIELDS),
    updated in place; buoy (N, 2); action (N,) raw actions (finite); wind (N, 2) for
    this frame; ``params`` a KernelParams as a record array (:func:`kernel_record`), read as
    ``p``; weights (REWARD_TERMS,). Outputs: outcome (N,) a
    code of OUTCOMES; touchdown (N, TOUCHDOWN_FIELDS) at the interpolated event, or at
    the frame end on truncation; terms (N, REWARD_TERMS); reward (N,); obs (N, OBS_NAMES)
    float32.
    """
    p = params[0]
    rate_mode = int(p.rate_mode)
    lo, hi, lag = p.alpha_low_rad, p.alpha_high_rad, p.wing_lag_s
    model = int(p.model)
    cl_max, cd_max, a_s, cd_par = p.cl_max, p.cd_max, p.alpha_stall_rad, p.cd_parasitic
    k, g = p.k_per_m, p.g_mps2
    n_sub = int(p.substeps)
    frame_dt = p.frame_dt_s
    h = frame_dt / n_sub
    radius = p.capture_radius_m  # v1: the overshoot line only, max(buoy_radius_m, perch_radius_m)
    rules, body_r, perch_r = int(p.rules), p.buoy_radius_m, p.perch_radius_m
    held = rate_mode == 0 and lag <= 0.0  # alpha is the command all frame: one coefficient evaluation
    for i in range(state.shape[0]):
        x, z, vx, vz = state[i, S_X], state[i, S_Z], state[i, S_VX], state[i, S_VZ]
        a0, t = state[i, S_ALPHA], state[i, S_T]
        xb, zb = buoy[i, 0], buoy[i, 1]
        wx, wz = wind[i, 0], wind[i, 1]
        cmd = min(max(action[i], p.action_low), p.action_high)
        d_start = math.sqrt((x - xb) * (x - xb) + (z - zb) * (z - zb))  # products, not ** (see below)
        size = abs(x) + abs(z) + abs(vx) + abs(vz) + abs(a0) + abs(t) + abs(xb) + abs(zb) + abs(wx) + abs(wz)
        finite = size + abs(cmd) <= OBS_MAX  # one test for all: NaN and inf fail it
        code = FLYING if finite else DIVERGED
        stall_time = 0.0
        # end-of-event values
        ex, ez, evx, evz, ea, et = x, z, vx, vz, a0, t
        cl_start, cd_start = coefficients_kernel(model, cmd, cl_max, cd_max, a_s, cd_par)
        cl_mid, cd_mid = cl_end, cd_end = cl_start, cd_start
        for j in range(n_sub if finite else 0):
            ta = j * h
            al_start = _alpha_at(rate_mode, a0, cmd, lag, lo, hi, ta)
            al_end = _alpha_at(rate_mode, a0, cmd, lag, lo, hi, ta + h)
            if not held:
                al_mid = _alpha_at(rate_mode, a0, cmd, lag, lo, hi, ta + 0.5 * h)
                cl_start, cd_start = coefficients_kernel(model, al_start, cl_max, cd_max, a_s, cd_par)
                cl_mid, cd_mid = coefficients_kernel(model, al_mid, cl_max, cd_max, a_s, cd_par)
                cl_end, cd_end = coefficients_kernel(model, al_end, cl_max, cd_max, a_s, cd_par)
            nx, nz, nvx, nvz = rk4_step(
                x,
                z,
                vx,
                vz,
                h,
                cl_start,
                cd_start,
                cl_mid,
                cd_mid,
                cl_end,
                cd_end,
                wx,
                wz,
                wx,
                wz,
                wx,
                wz,
                k,
                g,
            )
            if not _finite4(nx, nz, nvx, nvz):  # diverged: end at the last finite state
                code = DIVERGED
                ea, et = al_start, t + ta
                break
            ux, uz = nvx - wx, nvz - wz
            if math.sqrt(ux * ux + uz * uz) < p.stall_speed_mps:
                stall_time += h
            # ---- events on the segment (x, z) -> (nx, nz), linear in s ----
            s_best = 2.0
            c_best = FLYING
            px, pz = x - xb, z - zb
            dx, dz = nx - x, nz - z
            if rules == 0:  # v0: landed by closest approach to the buoy top
                seg2 = dx * dx + dz * dz
                s_near = 0.0 if seg2 == 0.0 else min(max(-(px * dx + pz * dz) / seg2, 0.0), 1.0)
                if s_near < 1.0:
                    qx, qz = px + s_near * dx, pz + s_near * dz
                    if qx * qx + qz * qz <= radius * radius:
                        s_best, c_best = s_near, LANDED
            else:  # v1: perched on the top, or struck the body
                s_best, c_best = perch_or_strike(px, pz, dx, dz, body_r, perch_r, zb - p.water_z_m)
            s = crossing(-z, -nz, -p.water_z_m)  # z falls through the water level
            if s < s_best:
                s_best, c_best = s, DITCHED
            if nvx > 0.0 and nx - xb > radius:  # past the buoy and moving away
                s = crossing(x - xb, nx - xb, radius) if x - xb < radius else 0.0
                if s < s_best:
                    s_best, c_best = s, OVERSHOT
            s = crossing(z, nz, p.z_max_m)
            if s < s_best:
                s_best, c_best = s, OUT_OF_BOUNDS
            s = crossing(xb - x, xb - nx, p.x_back_m)
            if s < s_best:
                s_best, c_best = s, OUT_OF_BOUNDS
            if s_best > 1.0 and math.sqrt(nvx * nvx + nvz * nvz) > p.v_max_mps:
                s_best, c_best = 1.0, OUT_OF_BOUNDS
            if p.somersault_terminates > 0.0:
                s = crossing(-vx, -nvx, 0.0)
                if s < s_best:
                    s_best, c_best = s, SOMERSAULT
            if c_best != FLYING:
                code = c_best
                ex, ez = x + s_best * dx, z + s_best * dz
                evx, evz = vx + s_best * (nvx - vx), vz + s_best * (nvz - vz)
                ea = al_start + s_best * (al_end - al_start)
                et = t + ta + s_best * h
                break
            x, z, vx, vz = nx, nz, nvx, nvz
        if code == DIVERGED:
            ex, ez, evx, evz = x, z, vx, vz
        elif code == FLYING:
            a_end = _alpha_at(rate_mode, a0, cmd, lag, lo, hi, frame_dt)
            ex, ez, evx, evz, ea, et = x, z, vx, vz, a_end, t + frame_dt
            state[i, S_FRAME] += 1.0
            if state[i, S_FRAME] >= p.max_frames:
                code = TIME_LIMIT
        state[i, S_X], state[i, S_Z], state[i, S_VX], state[i, S_VZ] = ex, ez, evx, evz
        state[i, S_ALPHA], state[i, S_T] = ea, et
        miss = math.sqrt((ex - xb) * (ex - xb) + (ez - zb) * (ez - zb))
        speed = math.sqrt(evx * evx + evz * evz)
        outcome[i] = code
        if code == FLYING:  # no end event: the row stays 0, as a vector env's info has it
            miss_td, speed_td, evx_td, evz_td, ea_td, et_td = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        else:
            miss_td, speed_td, evx_td, evz_td, ea_td, et_td = miss, speed, evx, evz, ea, et
        touchdown[i, TD_MISS], touchdown[i, TD_SPEED], touchdown[i, TD_VX] = miss_td, speed_td, evx_td
        touchdown[i, TD_VZ], touchdown[i, TD_ALPHA], touchdown[i, TD_TIME] = evz_td, ea_td, et_td
        success = (code == LANDED or code == PERCHED) and speed <= p.safe_speed_mps  # noqa: SIM109 (numba)
        touchdown[i, TD_SUCCESS] = 1.0 if success else 0.0
        if touchdown.shape[1] > TD_OFFSET:  # v1's columns: the path angle and the offset from the top
            touchdown[i, TD_PATH_ANGLE] = 0.0 if code == FLYING else math.atan2(evz_td, evx_td)
            touchdown[i, TD_OFFSET] = 0.0 if code == FLYING else ex - xb
        # ---- reward terms (weighted), each named in layout.REWARD_TERMS ----
        done = code != FLYING
        terms[i, R_PROGRESS] = weights[R_PROGRESS] * (d_start - miss)
        terms[i, R_ACCURACY] = -weights[R_ACCURACY] * miss if done else 0.0
        terms[i, R_TOUCHDOWN_SPEED] = (
            -weights[R_TOUCHDOWN_SPEED] * (speed - p.touchdown_speed_ref_mps) if done else 0.0
        )
        terms[i, R_SUCCESS] = weights[R_SUCCESS] if success else 0.0
        terms[i, R_DITCH] = (
            -weights[R_DITCH]
            if (
                code == DITCHED  # noqa: SIM109 (numba)
                or code == OUT_OF_BOUNDS
                or code == SOMERSAULT
                or code == DIVERGED
                or code == STRUCK
            )
            else 0.0
        )
        terms[i, R_STALL] = -weights[R_STALL] * stall_time
        # squares as products: numba compiles ``d ** 2`` as d * d, numpy's ``**`` on a float64
        # calls pow, and the interpreted kernel (gull_env.core.tiered) must give the same bits
        terms[i, R_EFFORT] = -weights[R_EFFORT] * ((ea - a0) * (ea - a0))
        r = 0.0
        for m in range(terms.shape[1]):
            r += terms[i, m]
        reward[i] = r
        write_obs(state, buoy, wind, p, i, obs)
        if code == DIVERGED:
            _scrub_row(i, state, touchdown, terms, reward, obs)


@njit(cache=True, nogil=True)
def write_obs_rows(state, buoy, wind, params, rows, obs):
    """:func:`write_obs` for every row in ``rows`` (``params``: :func:`kernel_record`)."""
    p = params[0]
    for i in rows:
        write_obs(state, buoy, wind, p, i, obs)


@njit(cache=True)
def write_obs(state, buoy, wind, p, i, obs):
    """The observation of row ``i`` from its true state (columns of layout.OBS_NAMES / OBS_NAMES_V1).

    With ``p.observe_airflow`` (v1) it adds the airspeed, clipped to ``p.airspeed_max_mps``, and
    the air-relative path angle, both in the wind held over the frame just flown (``wind``).
    """
    vx, vz = state[i, S_VX], state[i, S_VZ]
    obs[i, OBS_DX] = state[i, S_X] - buoy[i, 0]
    obs[i, OBS_DZ] = state[i, S_Z] - buoy[i, 1]
    obs[i, OBS_VX] = vx
    obs[i, OBS_VZ] = vz
    obs[i, OBS_ALPHA] = state[i, S_ALPHA]
    obs[i, OBS_TIME_LEFT] = max(p.time_limit_s - state[i, S_T], 0.0)
    if p.observe_airflow > 0.0 and obs.shape[1] > OBS_AIR_PATH_ANGLE:
        ux, uz = vx - wind[i, 0], vz - wind[i, 1]
        obs[i, OBS_AIRSPEED] = min(math.sqrt(ux * ux + uz * uz), p.airspeed_max_mps)
        obs[i, OBS_AIR_PATH_ANGLE] = math.atan2(uz, ux)


#: the kernel; it releases the GIL so that row ranges of a large batch run on several threads
#: (gull_env.core.threads), which wait without spinning when the machine is busy. Both entry points
#: answer as plain Python while they compile in the background (gull_env.core.tiered)
frame_kernel = tiered(njit(cache=True, nogil=True)(_frame_kernel), record_args=(4,))
write_obs_rows = tiered(write_obs_rows, record_args=(3,), rows_of=lambda args: len(args[4]))
