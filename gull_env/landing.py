"""Landing task shared by GullLanding-v0 and its batched vector environment.

Everything a step does to the physics happens in :func:`frame_kernel`, one
numba kernel over a batch of environments (the single env is a batch of 1).
It advances the physics core (:func:`gull_env.physics.rk4_step`) over one
control frame, detects the end-of-episode events between RK4 sub-steps and
computes the named reward terms. Resets, wind and randomness live in plain
numpy helpers here, fed by each environment's ``np_random``.
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass, field, fields

import numpy as np
from numba import njit, prange

from .coefficients import FLAT_PLATE, PAPER, coefficients_kernel
from .params import TABLE1_V0_MPS, GullParams
from .physics import rk4_step

__all__ = ["LandingConfig", "OUTCOMES", "REWARD_TERMS", "frame_kernel", "OBS_NAMES"]

#: outcome codes of the kernel; 0 means the episode goes on
OUTCOMES = ("flying", "landed", "ditched", "overshot", "out_of_bounds", "somersault", "time_limit")
FLYING, LANDED, DITCHED, OVERSHOT, OUT_OF_BOUNDS, SOMERSAULT, TIME_LIMIT = range(7)
REWARD_TERMS = ("progress", "accuracy", "touchdown_speed", "success", "ditch", "stall", "effort")
DEFAULT_REWARD_WEIGHTS = {
    "progress": 1.0, "accuracy": 10.0, "touchdown_speed": 1.0, "success": 10.0,
    "ditch": 5.0, "stall": 1.0, "effort": 1.0,
}
OBS_NAMES = ("dx_buoy_m", "dz_buoy_m", "vx_mps", "vz_mps", "alpha_rad", "time_left_s")
TOUCHDOWN_FIELDS = ("miss_distance_m", "speed_mps", "vx_mps", "vz_mps", "alpha_rad", "time_s")

# MIL-F-8785C low-altitude turbulence: wind speed at 20 ft [kt] for each intensity
_W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
_KT = 0.514444  # [m/s per knot]
_FT = 0.3048  # [m per foot]


def _reference_points():
    from .flight import load_reference_flight

    f = load_reference_flight()
    return (float(f.x[0]), float(f.z[0])), f.landing_point, float(f.alpha[0])


@dataclass(frozen=True)
class LandingConfig:
    """All keyword arguments of GullLanding-v0, validated (see the env docstring)."""

    coefficients: str = "paper"
    cl_max: float = 2.25
    cd_max: float = 1.25
    cd0: float = 0.0
    control_hz: float = 59.94
    substeps: int = 2
    time_limit_s: float = 3.0
    action_mode: str = "alpha"
    alpha_low_rad: float = -0.5
    alpha_high_rad: float = 1.8
    max_alpha_rate_radps: float = 8.0
    wing_lag_s: float = 0.0
    capture_radius_m: float = 0.2
    safe_speed_mps: float = 5.0
    stall_speed_mps: float = 2.0
    touchdown_speed_ref_mps: float = 0.0
    somersault_terminates: bool = False
    x_back_m: float = 20.0
    z_max_m: float = 12.0
    v_max_mps: float = 25.0
    water_z_m: float = 0.0
    buoy_m: tuple | None = None
    start_m: tuple | None = None
    v0_mps: tuple = TABLE1_V0_MPS
    alpha0_rad: float | None = None
    wind_mps: tuple = (0.0, 0.0)
    wind_random_mps: float = 0.0
    gust_mps: float = 0.0
    gust_start_s: float = 0.5
    gust_length_s: float = 0.5
    turbulence: str | None = None
    init_speed_frac: float = 0.0
    init_height_m: float = 0.0
    init_x_m: float = 0.0
    init_path_angle_rad: float = 0.0
    obs_noise_std: float | tuple = 0.0
    reward_weights: dict | None = None
    params: GullParams = field(default_factory=GullParams)

    def __post_init__(self) -> None:
        def num(name, lo=None, hi=None, lo_open=False, allow_none=False):
            v = getattr(self, name)
            if v is None and allow_none:
                return
            try:
                f = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be a number, got {v!r}") from None
            if not math.isfinite(f) or (lo is not None and (f <= lo if lo_open else f < lo)) or (hi is not None and f > hi):
                rng = f"{'(' if lo_open else '['}{lo}, {hi if hi is not None else 'inf'}]"
                raise ValueError(f"{name} must be finite and in {rng}, got {v!r}")
            object.__setattr__(self, name, f)

        def pair(name, allow_none=False):
            v = getattr(self, name)
            if v is None and allow_none:
                return
            try:
                a, b = (float(c) for c in v)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be a pair of numbers, got {v!r}") from None
            if not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError(f"{name} must be finite, got {v!r}")
            object.__setattr__(self, name, (a, b))

        if self.coefficients not in ("paper", "flat_plate"):
            raise ValueError(f"coefficients must be 'paper' or 'flat_plate', got {self.coefficients!r}")
        if self.action_mode not in ("alpha", "alpha_rate"):
            raise ValueError(f"action_mode must be 'alpha' or 'alpha_rate', got {self.action_mode!r}")
        if self.turbulence not in (None, "light", "moderate", "severe"):
            raise ValueError(f"turbulence must be None, 'light', 'moderate' or 'severe', got {self.turbulence!r}")
        for name in ("cl_max", "cd_max", "cd0", "wing_lag_s", "wind_random_mps", "init_speed_frac",
                     "init_height_m", "init_x_m", "init_path_angle_rad", "gust_start_s"):
            num(name, 0.0)
        for name in ("control_hz", "time_limit_s", "max_alpha_rate_radps", "capture_radius_m", "safe_speed_mps",
                     "x_back_m", "z_max_m", "v_max_mps", "gust_length_s"):
            num(name, 0.0, lo_open=True)
        num("stall_speed_mps", 0.0)
        num("touchdown_speed_ref_mps", 0.0)
        num("gust_mps")
        num("water_z_m")
        num("alpha_low_rad", -math.pi, math.pi)
        num("alpha_high_rad", -math.pi, math.pi)
        num("alpha0_rad", -math.pi, math.pi, allow_none=True)
        if not self.alpha_low_rad < self.alpha_high_rad:
            raise ValueError(f"alpha_low_rad must be < alpha_high_rad, got {self.alpha_low_rad} >= {self.alpha_high_rad}")
        if self.init_speed_frac >= 1.0:
            raise ValueError(f"init_speed_frac must be < 1, got {self.init_speed_frac}")
        if not (isinstance(self.substeps, (int, np.integer)) and not isinstance(self.substeps, bool) and 1 <= self.substeps <= 1000):
            raise ValueError(f"substeps must be an integer in [1, 1000], got {self.substeps!r}")
        object.__setattr__(self, "substeps", int(self.substeps))
        if self.wing_lag_s > 0 and self.action_mode != "alpha":
            raise ValueError("wing_lag_s applies to action_mode='alpha' only (the rate limit is the wing model of 'alpha_rate')")
        if not isinstance(self.somersault_terminates, (bool, np.bool_)):
            raise ValueError(f"somersault_terminates must be True or False, got {self.somersault_terminates!r}")
        for name in ("wind_mps", "v0_mps"):
            pair(name)
        for name in ("buoy_m", "start_m"):
            pair(name, allow_none=True)
        noise = np.broadcast_to(np.asarray(self.obs_noise_std, dtype=np.float64), (6,)) if np.ndim(self.obs_noise_std) in (0, 1) and np.size(self.obs_noise_std) in (1, 6) else None
        if noise is None or not np.all(np.isfinite(noise)) or np.any(noise < 0):
            raise ValueError(f"obs_noise_std must be a number >= 0 or 6 of them (one per observation), got {self.obs_noise_std!r}")
        object.__setattr__(self, "obs_noise_std", tuple(float(v) for v in noise))
        weights = dict(DEFAULT_REWARD_WEIGHTS)
        if self.reward_weights is not None:
            if not isinstance(self.reward_weights, dict):
                raise ValueError(f"reward_weights must be a dict of {REWARD_TERMS}, got {self.reward_weights!r}")
            unknown = set(self.reward_weights) - set(REWARD_TERMS)
            if unknown:
                raise ValueError(f"reward_weights: unknown term(s) {sorted(unknown)}; known: {', '.join(REWARD_TERMS)}")
            for k, v in self.reward_weights.items():
                if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v)):
                    raise ValueError(f"reward_weights[{k!r}] must be a finite number, got {v!r}")
                weights[k] = float(v)
        object.__setattr__(self, "reward_weights", weights)
        if not isinstance(self.params, GullParams):
            raise ValueError(f"params must be a GullParams, got {type(self.params).__name__}")
        start, land, alpha0 = _reference_points()
        if self.start_m is None:
            object.__setattr__(self, "start_m", start)
        if self.buoy_m is None:
            object.__setattr__(self, "buoy_m", land)
        if self.alpha0_rad is None:
            object.__setattr__(self, "alpha0_rad", alpha0)
        self.check_start((*self.start_m, *self.v0_mps), self.buoy_m, "start_m/buoy_m/v0_mps")

    @classmethod
    def from_kwargs(cls, **kwargs) -> "LandingConfig":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"unknown keyword argument(s) {unknown}; see the GullLandingEnv docstring")
        return cls(**kwargs)

    # ----- derived quantities -------------------------------------------------
    @property
    def frame_dt_s(self) -> float:
        return 1.0 / self.control_hz

    @property
    def max_frames(self) -> int:
        """Frames until truncation: the first frame boundary at or after time_limit_s."""
        return int(math.ceil(self.time_limit_s * self.control_hz - 1e-9))

    @property
    def randomized(self) -> bool:
        return any((self.init_speed_frac, self.init_height_m, self.init_x_m, self.init_path_angle_rad, self.wind_random_mps))

    @property
    def time_varying_wind(self) -> bool:
        return self.gust_mps != 0.0 or self.turbulence is not None

    @property
    def action_bounds(self) -> tuple[float, float]:
        if self.action_mode == "alpha":
            return self.alpha_low_rad, self.alpha_high_rad
        return -self.max_alpha_rate_radps, self.max_alpha_rate_radps

    def obs_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """True bounds of the observation.

        The episode ends on the edge of the flight region (water, z_max_m,
        x_back_m behind the buoy, capture radius past it, v_max_mps), at the
        interpolated event point, so each bound is that edge plus a 1 m (or
        1 m/s) margin for the last sub-step.
        """
        span = self.z_max_m - self.water_z_m
        v = self.v_max_mps + 1.0
        lo = np.array([-(self.x_back_m + 1.0), -span - 1.0, -v, -v, self.alpha_low_rad, 0.0])
        hi = np.array([self.capture_radius_m + 1.0, span + 1.0, v, v, self.alpha_high_rad, self.time_limit_s])
        return lo, hi

    def spaces(self):
        """(action_space, observation_space) of one environment, float32 Boxes."""
        from gymnasium import spaces

        a_lo, a_hi = self.action_bounds
        lo, hi = self.obs_bounds()
        return (spaces.Box(np.float32(a_lo), np.float32(a_hi), shape=(1,), dtype=np.float32),
                spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32))

    def check_start(self, state, buoy, where: str) -> None:
        x, z, vx, vz = state[:4]
        xb, zb = buoy
        if not (self.water_z_m < zb < self.z_max_m):
            raise ValueError(f"{where}: the buoy height must lie in (water_z_m, z_max_m) = ({self.water_z_m}, {self.z_max_m}), got {zb}")
        if not (self.water_z_m < z < self.z_max_m):
            raise ValueError(f"{where}: the start height must lie in (water_z_m, z_max_m) = ({self.water_z_m}, {self.z_max_m}), got {z}")
        if not (xb - self.x_back_m < x < xb + self.capture_radius_m):
            raise ValueError(f"{where}: the start x' must lie within x_back_m={self.x_back_m} before the buoy, got x'={x}, buoy x'={xb}")
        if not math.hypot(vx, vz) < self.v_max_mps:
            raise ValueError(f"{where}: the start speed must be below v_max_mps={self.v_max_mps}")

    def kernel_config(self) -> np.ndarray:
        """Scalars of :func:`frame_kernel`, in the order of the ``_C_*`` indices."""
        c = np.zeros(_C_SIZE)
        c[_C_MODE] = 0.0 if self.action_mode == "alpha" else 1.0
        c[_C_LO], c[_C_HI] = self.alpha_low_rad, self.alpha_high_rad
        c[_C_RATE] = self.max_alpha_rate_radps
        c[_C_LAG] = self.wing_lag_s
        c[_C_MODEL] = PAPER if self.coefficients == "paper" else FLAT_PLATE
        c[_C_CL], c[_C_CD], c[_C_AS], c[_C_CD0] = self.cl_max, self.cd_max, math.pi / 8, self.cd0
        c[_C_K], c[_C_G] = self.params.k_per_m, self.params.g_mps2
        c[_C_DT] = self.frame_dt_s
        c[_C_NSUB] = self.substeps
        c[_C_R] = self.capture_radius_m
        c[_C_SAFE] = self.safe_speed_mps
        c[_C_STALL] = self.stall_speed_mps
        c[_C_VREF] = self.touchdown_speed_ref_mps
        c[_C_SOM] = 1.0 if self.somersault_terminates else 0.0
        c[_C_XBACK], c[_C_ZMAX], c[_C_VMAX], c[_C_WATER] = self.x_back_m, self.z_max_m, self.v_max_mps, self.water_z_m
        c[_C_TLIM] = self.time_limit_s
        c[_C_NFRAMES] = self.max_frames
        return c

    def weights_array(self) -> np.ndarray:
        return np.array([self.reward_weights[k] for k in REWARD_TERMS])

    # ----- turbulence (Dryden, MIL-F-8785C low altitude) ----------------------
    def dryden(self) -> tuple[float, float, float, float]:
        """(sigma_u, sigma_w [m/s], L_u, L_w [m]) at the start height (floored at 10 ft)."""
        h_ft = max((self.start_m[1] - self.water_z_m) / _FT, 10.0)
        sigma_w = 0.1 * _W20_KT[self.turbulence] * _KT
        s = 0.177 + 0.000823 * h_ft
        return sigma_w / s**0.4, sigma_w, h_ft / s**1.2 * _FT, h_ft * _FT


# indices into the kernel's configuration vector
(_C_MODE, _C_LO, _C_HI, _C_RATE, _C_LAG, _C_MODEL, _C_CL, _C_CD, _C_AS, _C_CD0, _C_K, _C_G, _C_DT, _C_NSUB, _C_R,
 _C_SAFE, _C_STALL, _C_SOM, _C_XBACK, _C_ZMAX, _C_VMAX, _C_WATER, _C_TLIM, _C_NFRAMES, _C_VREF, _C_SIZE) = range(26)


@njit(cache=True)
def _alpha_at(mode, a0, cmd, lag, lo, hi, tau):
    """Wing angle [rad] a time ``tau`` [s] into the frame."""
    if mode == 0:
        if lag > 0.0:
            return cmd + (a0 - cmd) * math.exp(-tau / lag)
        return cmd
    return min(max(a0 + cmd * tau, lo), hi)


@njit(cache=True)
def _crossing(a, b, level):
    """Fraction s in [0, 1] where a linear segment a->b crosses ``level`` upwards, else 2."""
    if a < level <= b:
        return (level - a) / (b - a)
    return 2.0


def _frame_kernel(state, buoy, action, wind, cfg, weights, outcome, touchdown, terms, reward, obs):
    """Advance every environment of the batch by one control frame.

    state (N, 7): x, z, vx, vz, alpha, t, frame count -- updated in place.
    buoy (N, 2); action (N,) raw actions (finite); wind (N, 2) for this frame.
    Outputs: outcome (N,) code of OUTCOMES; touchdown (N, 7) per TOUCHDOWN_FIELDS
    (at the interpolated event, or at the frame end on truncation), then the success flag (1/0);
    terms (N, 7) weighted reward terms per REWARD_TERMS; reward (N,); obs (N, 6) float32.
    """
    mode = int(cfg[_C_MODE])
    lo, hi, lag = cfg[_C_LO], cfg[_C_HI], cfg[_C_LAG]
    model = int(cfg[_C_MODEL])
    clm, cdm, a_s, cd0 = cfg[_C_CL], cfg[_C_CD], cfg[_C_AS], cfg[_C_CD0]
    k, g = cfg[_C_K], cfg[_C_G]
    n_sub = int(cfg[_C_NSUB])
    frame_dt = cfg[_C_DT]
    h = frame_dt / n_sub
    radius = cfg[_C_R]
    for i in prange(state.shape[0]):
        x, z, vx, vz, a0, t = state[i, 0], state[i, 1], state[i, 2], state[i, 3], state[i, 4], state[i, 5]
        xb, zb = buoy[i, 0], buoy[i, 1]
        wx, wz = wind[i, 0], wind[i, 1]
        if mode == 0:
            cmd = min(max(action[i], lo), hi)
        else:
            cmd = min(max(action[i], -cfg[_C_RATE]), cfg[_C_RATE])
        d_start = math.sqrt((x - xb) ** 2 + (z - zb) ** 2)
        code = FLYING
        stall_time = 0.0
        # end-of-event values
        ex, ez, evx, evz, ea, et = x, z, vx, vz, a0, t
        for j in range(n_sub):
            ta = j * h
            al0 = _alpha_at(mode, a0, cmd, lag, lo, hi, ta)
            alm = _alpha_at(mode, a0, cmd, lag, lo, hi, ta + 0.5 * h)
            al1 = _alpha_at(mode, a0, cmd, lag, lo, hi, ta + h)
            cl0, cd_0 = coefficients_kernel(model, al0, clm, cdm, a_s, cd0)
            clmid, cdmid = coefficients_kernel(model, alm, clm, cdm, a_s, cd0)
            cl1, cd_1 = coefficients_kernel(model, al1, clm, cdm, a_s, cd0)
            nx, nz, nvx, nvz = rk4_step(x, z, vx, vz, h, cl0, cd_0, clmid, cdmid, cl1, cd_1,
                                        wx, wz, wx, wz, wx, wz, k, g)
            ux, uz = nvx - wx, nvz - wz
            if math.sqrt(ux * ux + uz * uz) < cfg[_C_STALL]:
                stall_time += h
            # ---- events on the segment (x, z) -> (nx, nz), linear in s ----
            s_best = 2.0
            c_best = FLYING
            px, pz = x - xb, z - zb
            dx, dz = nx - x, nz - z
            seg2 = dx * dx + dz * dz
            s_near = 0.0 if seg2 == 0.0 else min(max(-(px * dx + pz * dz) / seg2, 0.0), 1.0)
            if s_near < 1.0:
                qx, qz = px + s_near * dx, pz + s_near * dz
                if qx * qx + qz * qz <= radius * radius:
                    s_best, c_best = s_near, LANDED
            s = _crossing(-z, -nz, -cfg[_C_WATER])  # z falls through the water level
            if s < s_best:
                s_best, c_best = s, DITCHED
            if nvx > 0.0 and nx - xb > radius:  # past the buoy and moving away
                s = _crossing(x - xb, nx - xb, radius) if x - xb < radius else 0.0
                if s < s_best:
                    s_best, c_best = s, OVERSHOT
            s = _crossing(z, nz, cfg[_C_ZMAX])
            if s < s_best:
                s_best, c_best = s, OUT_OF_BOUNDS
            s = _crossing(xb - x, xb - nx, cfg[_C_XBACK])
            if s < s_best:
                s_best, c_best = s, OUT_OF_BOUNDS
            if s_best > 1.0 and math.sqrt(nvx * nvx + nvz * nvz) > cfg[_C_VMAX]:
                s_best, c_best = 1.0, OUT_OF_BOUNDS
            if cfg[_C_SOM] > 0.0:
                s = _crossing(-vx, -nvx, 0.0)
                if s < s_best:
                    s_best, c_best = s, SOMERSAULT
            if c_best != FLYING:
                code = c_best
                ex, ez = x + s_best * dx, z + s_best * dz
                evx, evz = vx + s_best * (nvx - vx), vz + s_best * (nvz - vz)
                ea = al0 + s_best * (al1 - al0)
                et = t + ta + s_best * h
                break
            x, z, vx, vz = nx, nz, nvx, nvz
        if code == FLYING:
            a_end = _alpha_at(mode, a0, cmd, lag, lo, hi, frame_dt)
            ex, ez, evx, evz, ea, et = x, z, vx, vz, a_end, t + frame_dt
            state[i, 6] += 1.0
            if state[i, 6] >= cfg[_C_NFRAMES]:
                code = TIME_LIMIT
        state[i, 0], state[i, 1], state[i, 2], state[i, 3], state[i, 4], state[i, 5] = ex, ez, evx, evz, ea, et
        miss = math.sqrt((ex - xb) ** 2 + (ez - zb) ** 2)
        speed = math.sqrt(evx * evx + evz * evz)
        outcome[i] = code
        touchdown[i, 0], touchdown[i, 1], touchdown[i, 2] = miss, speed, evx
        touchdown[i, 3], touchdown[i, 4], touchdown[i, 5] = evz, ea, et
        success = code == LANDED and speed <= cfg[_C_SAFE]
        touchdown[i, 6] = 1.0 if success else 0.0
        # ---- reward terms (weighted) ----
        done = code != FLYING
        terms[i, 0] = weights[0] * (d_start - miss)
        terms[i, 1] = -weights[1] * miss if done else 0.0
        terms[i, 2] = -weights[2] * (speed - cfg[_C_VREF]) if done else 0.0
        terms[i, 3] = weights[3] if success else 0.0
        terms[i, 4] = -weights[4] if (code == DITCHED or code == OUT_OF_BOUNDS or code == SOMERSAULT) else 0.0
        terms[i, 5] = -weights[5] * stall_time
        terms[i, 6] = -weights[6] * (ea - a0) ** 2
        r = 0.0
        for m in range(terms.shape[1]):
            r += terms[i, m]
        reward[i] = r
        write_obs(state, buoy, cfg, i, obs)


@njit(cache=True)
def write_obs(state, buoy, cfg, i, obs):
    obs[i, 0] = state[i, 0] - buoy[i, 0]
    obs[i, 1] = state[i, 1] - buoy[i, 1]
    obs[i, 2] = state[i, 2]
    obs[i, 3] = state[i, 3]
    obs[i, 4] = state[i, 4]
    obs[i, 5] = max(cfg[_C_TLIM] - state[i, 5], 0.0)


#: serial kernel (single env, small batches) and a multi-threaded twin for large batches, one source
def _twin(fn, name):
    # a distinct function object (own qualname) so numba caches the two compilations apart
    twin = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__, fn.__closure__)
    twin.__qualname__ = name
    return twin


frame_kernel = njit(cache=True)(_frame_kernel)
frame_kernel_parallel = njit(cache=True, parallel=True)(_twin(_frame_kernel, "_frame_kernel_parallel"))


# ----- resets and wind (numpy; randomness from the caller's np_random) ---------------

def initial_state(cfg: LandingConfig, rng: np.random.Generator, options: dict | None):
    """(state (7,), buoy (2,), wind offset (2,), turbulence state (2,)) for a new episode.

    ``options``: {"nominal": True} gives the exact nominal start with no random
    draw at all; {"state": (x, z, vx, vz[, alpha])} and {"buoy": (x, z)} override.
    """
    options = {} if options is None else dict(options)
    unknown = set(options) - {"nominal", "state", "buoy"}
    if unknown:
        raise ValueError(f"reset options: unknown key(s) {sorted(unknown)}; known: nominal, state, buoy")
    x, z = cfg.start_m
    vx, vz = cfg.v0_mps
    alpha = cfg.alpha0_rad
    offset = np.array([cfg.wind_mps[0], cfg.wind_mps[1]])
    turb = np.zeros(2)
    if not options.get("nominal", False):
        if cfg.randomized:
            u = rng.uniform(-1.0, 1.0, size=5)
            speed = math.hypot(vx, vz) * (1.0 + cfg.init_speed_frac * u[0])
            gamma = math.atan2(vz, vx) + cfg.init_path_angle_rad * u[1]
            vx, vz = speed * math.cos(gamma), speed * math.sin(gamma)
            z += cfg.init_height_m * u[2]
            x += cfg.init_x_m * u[3]
            offset[0] += cfg.wind_random_mps * u[4]
        if cfg.turbulence is not None:
            su, sw, _, _ = cfg.dryden()
            turb = rng.normal(size=2) * np.array([su, sw])
    if "state" in options:
        st = np.asarray(options["state"], dtype=np.float64).ravel()
        if st.size not in (4, 5) or not np.all(np.isfinite(st)):
            raise ValueError(f"reset options['state'] must be 4 or 5 finite numbers (x, z, vx, vz[, alpha]), got {options['state']!r}")
        x, z, vx, vz = st[:4]
        if st.size == 5:
            alpha = st[4]
    buoy = np.asarray(cfg.buoy_m if "buoy" not in options else options["buoy"], dtype=np.float64).ravel()
    if buoy.size != 2 or not np.all(np.isfinite(buoy)):
        raise ValueError(f"reset options['buoy'] must be two finite numbers (x, z), got {options.get('buoy')!r}")
    cfg.check_start((x, z, vx, vz), buoy, "reset")
    state = np.array([x, z, vx, vz, min(max(alpha, cfg.alpha_low_rad), cfg.alpha_high_rad), 0.0, 0.0])
    return state, buoy, offset, turb


def gust_profile(cfg: LandingConfig, t):
    """Discrete 1 - cos gust added to w_x' [m/s] at time(s) t [s]."""
    u = (np.asarray(t) - cfg.gust_start_s) / cfg.gust_length_s
    return np.where((u >= 0.0) & (u <= 1.0), 0.5 * cfg.gust_mps * (1.0 - np.cos(2.0 * math.pi * u)), 0.0)


def advance_turbulence(cfg: LandingConfig, turb: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """One frame of first-order Dryden filters (exact AR(1) discretisation).

    The longitudinal filter is Dryden's; the vertical one is approximated by a
    first-order filter with Dryden's L_w and sigma_w. ``noise`` ~ N(0, 1), (..., 2).
    """
    su, sw, lu, lw = cfg.dryden()
    v_ref = math.hypot(*cfg.v0_mps)
    a = np.exp(-v_ref * cfg.frame_dt_s / np.array([lu, lw]))
    return a * turb + np.array([su, sw]) * np.sqrt(1.0 - a * a) * noise


def frame_wind(cfg: LandingConfig, t, offset, turb):
    """Wind (w_x', w_z) [m/s] held over the frame that starts at time t."""
    w = np.array(offset, dtype=np.float64, copy=True)
    if cfg.gust_mps != 0.0:
        w[..., 0] += gust_profile(cfg, t)
    if cfg.turbulence is not None:
        w += turb
    return w
