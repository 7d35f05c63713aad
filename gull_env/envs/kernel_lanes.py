"""The frame kernel's lanes: 16 env rows stepped side by side, one RK4 stage at a time.

:func:`gull_env.envs.kernel.frame_kernel` copies a block of LANES rows into a lane scratch
``ln`` (rows LN_*, each LANES wide), steps them all with :func:`rk4_lanes` and flags with
:func:`flag_events` the lanes whose sub-step may end the episode; only those run the exact event
code. Each loop here is branch-free over the lanes, so LLVM turns it into SIMD code with several
independent square roots in flight, where one row after the other waits for each stage. The
arithmetic, and so every bit, is that of :func:`gull_env.core.physics.rk4_step` (no fast-math
flags). The per-row scratch ``rs`` (rows RS_*) holds what the kernel keeps of each row meanwhile.
"""

from __future__ import annotations

import math

from ..core.jit import njit
from ..core.physics import accel, rk4_finish, rk4_stage_velocity

__all__ = ["LANES", "LN_ROWS", "RS_ROWS", "OBS_MAX", "finite4", "rk4_lanes", "loose", "flag_events"]

#: the largest magnitude a float32 observation holds (numpy.finfo(numpy.float32).max): a state
#: beyond it, or NaN, has diverged
OBS_MAX = 3.4028234663852886e38


@njit(cache=True, inline="always")
def finite4(a, b, c, d):
    """True if the four values are finite and, together, within the float32 range of the observation."""
    return abs(a) + abs(b) + abs(c) + abs(d) <= OBS_MAX


#: env rows stepped side by side, one RK4 stage at a time (:func:`rk4_lanes`)
LANES = 16
# rows of the lane scratch ``ln`` (each LANES wide): the state at the sub-step's start, after it,
# the coefficients at its start, middle and end, the wind, the stage accelerations, the airspeed after it
LN_X, LN_Z, LN_VX, LN_VZ, LN_NX, LN_NZ, LN_NVX, LN_NVZ = 0, 1, 2, 3, 4, 5, 6, 7
LN_CL0, LN_CD0, LN_CLM, LN_CDM, LN_CL1, LN_CD1, LN_WX, LN_WZ = 8, 9, 10, 11, 12, 13, 14, 15
LN_A1X, LN_A1Z, LN_A2X, LN_A2Z, LN_A3X, LN_A3Z, LN_A4X, LN_A4Z, LN_AIRSPEED = (
    16,
    17,
    18,
    19,
    20,
    21,
    22,
    23,
    24,
)
LN_XB, LN_ZB, LN_MAYBE = 25, 26, 27  # the buoy top, and 1.0 where the sub-step may end the episode
LN_ROWS = 28
# rows of the per-row scratch ``rs``: the clipped command, the distance to the buoy top at the
# frame's start, the stall time, and the state at the episode's end event (x, z, vx, vz, alpha, t)
RS_CMD, RS_D_START, RS_STALL, RS_EX, RS_EZ, RS_EVX, RS_EVZ, RS_EA, RS_ET = 0, 1, 2, 3, 4, 5, 6, 7, 8
RS_ROWS = 9


@njit(cache=True, inline="always")
def rk4_lanes(ln, m, h, k, g):
    """One RK4 sub-step of lanes 0..m-1 of ``ln``, stage by stage, with the arithmetic of ``rk4_step``.

    Each stage (:func:`~gull_env.core.physics.accel`, then
    :func:`~gull_env.core.physics.rk4_stage_velocity`, and :func:`~gull_env.core.physics.rk4_finish`
    at the end) is one loop over the lanes, which LLVM turns into SIMD code with several
    independent square roots in flight; one row after the other, each stage waits for the last.
    Without fast-math flags the bits are those of :func:`gull_env.core.physics.rk4_step`.
    """
    for j in range(m):
        ln[LN_A1X, j], ln[LN_A1Z, j] = accel(
            ln[LN_VX, j], ln[LN_VZ, j], ln[LN_WX, j], ln[LN_WZ, j], ln[LN_CL0, j], ln[LN_CD0, j], k, g
        )
    for j in range(m):
        vx, vz = rk4_stage_velocity(ln[LN_VX, j], ln[LN_VZ, j], 0.5 * h, ln[LN_A1X, j], ln[LN_A1Z, j])
        ln[LN_A2X, j], ln[LN_A2Z, j] = accel(
            vx, vz, ln[LN_WX, j], ln[LN_WZ, j], ln[LN_CLM, j], ln[LN_CDM, j], k, g
        )
    for j in range(m):
        vx, vz = rk4_stage_velocity(ln[LN_VX, j], ln[LN_VZ, j], 0.5 * h, ln[LN_A2X, j], ln[LN_A2Z, j])
        ln[LN_A3X, j], ln[LN_A3Z, j] = accel(
            vx, vz, ln[LN_WX, j], ln[LN_WZ, j], ln[LN_CLM, j], ln[LN_CDM, j], k, g
        )
    for j in range(m):
        vx, vz = rk4_stage_velocity(ln[LN_VX, j], ln[LN_VZ, j], h, ln[LN_A3X, j], ln[LN_A3Z, j])
        ln[LN_A4X, j], ln[LN_A4Z, j] = accel(
            vx, vz, ln[LN_WX, j], ln[LN_WZ, j], ln[LN_CL1, j], ln[LN_CD1, j], k, g
        )
    for j in range(m):
        nx, nz, nvx, nvz = rk4_finish(
            ln[LN_X, j],
            ln[LN_Z, j],
            ln[LN_VX, j],
            ln[LN_VZ, j],
            h,
            ln[LN_A1X, j],
            ln[LN_A1Z, j],
            ln[LN_A2X, j],
            ln[LN_A2Z, j],
            ln[LN_A3X, j],
            ln[LN_A3Z, j],
            ln[LN_A4X, j],
            ln[LN_A4Z, j],
        )
        ln[LN_NX, j], ln[LN_NZ, j], ln[LN_NVX, j], ln[LN_NVZ, j] = nx, nz, nvx, nvz
        ux, uz = nvx - ln[LN_WX, j], nvz - ln[LN_WZ, j]
        ln[LN_AIRSPEED, j] = math.sqrt(ux * ux + uz * uz)


@njit(cache=True, inline="always")
def loose(bound):
    """``bound`` widened by 1e-6 relative and 1e-9 absolute: far above the rounding of any test near it.

    For v0's capture test: a lane with |p_x| above ``loose(r + |d_x|)`` has every point of its
    segment, as the exact code computes it, outside the radius r with room to spare.
    """
    return bound * (1.0 + 1e-6) + 1e-9


@njit(cache=True, inline="always")
def flag_events(ln, m, rules, radius, reach, water_z, z_max, x_back, v_max, somersault):
    """``ln[LN_MAYBE]``: 1.0 in the lanes (0..m-1) whose sub-step may have an event, 0.0 where it has none.

    One branch-free loop over the lanes. Each test is the event's own comparison where that is
    cheap (divergence, the water, overshoot, the bounds, somersault, v1's test beside or above
    the buoy, :func:`~gull_env.envs.events.perch_or_strike`), or a looser one (v0's capture circle,
    with a margin far above rounding; the speed limit, compared squared with a margin), so a lane
    at 0.0 would have no event in the exact code and skips it.
    """
    for j in range(m):
        x, z, nx, nz, nvx, nvz = (
            ln[LN_X, j],
            ln[LN_Z, j],
            ln[LN_NX, j],
            ln[LN_NZ, j],
            ln[LN_NVX, j],
            ln[LN_NVZ, j],
        )
        px, pz, dx, dz = x - ln[LN_XB, j], z - ln[LN_ZB, j], nx - x, nz - z
        maybe = not finite4(nx, nz, nvx, nvz)
        maybe |= nz <= water_z
        maybe |= nvx > 0.0 and nx - ln[LN_XB, j] > radius
        maybe |= nz >= z_max
        maybe |= ln[LN_XB, j] - nx >= x_back
        maybe |= nvx * nvx + nvz * nvz > v_max * v_max * (1.0 - 1e-9)
        maybe |= somersault and nvx <= 0.0
        if rules == 0:  # within the capture radius on both axes, loosely: |q_x| >= |p_x| - |d_x|
            maybe |= abs(px) <= loose(radius + abs(dx)) and abs(pz) <= loose(radius + abs(dz))
        else:
            maybe |= not (
                (px > reach and px + dx > reach)
                or (px < -reach and px + dx < -reach)
                or (pz > 0.0 and pz + dz > 0.0)
            )
        ln[LN_MAYBE, j] = 1.0 if maybe else 0.0
