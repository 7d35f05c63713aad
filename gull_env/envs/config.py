"""The configuration of a GullLanding episode: every keyword argument, validated once."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, fields
from typing import ClassVar

import numpy as np

from ..core.checks import check_number
from ..core.coefficients import FLAT_PLATE, PAPER
from ..core.constants import ALPHA_STALL_RAD, EPISODE_TIME_LIMIT_S, FRAME_RATE_HZ, PAPER_FIT, TABLE1_V0_MPS
from ..core.files import excerpt
from ..core.params import GullParams
from .kernel import KernelParams
from .layout import (
    DEFAULT_REWARD_WEIGHTS,
    OBS_NAMES,
    OUTCOMES_V0,
    REWARD_TERMS,
    S_VX,
    S_VZ,
    S_X,
    S_Z,
    TOUCHDOWN_FIELDS,
)
from .wind import TURBULENCE_LEVELS, dryden_parameters

__all__ = [
    "LandingConfig",
    "frames_in",
    "DEFAULT_MAX_FRAMES",
    "V0_START_M",
    "V0_BUOY_M",
    "V0_ALPHA0_RAD",
    "WIND_KWARGS",
    "DRAW_KWARGS",
]

#: the env keywords that make wind (steady, random, turbulence, gusts; some are v1's only)
WIND_KWARGS = (
    "wind_mps",
    "wind_random_mps",
    "turbulence",
    "turbulence_intensity",
    "gust_mps",
    "gust_start_s",
    "gust_length_s",
    "gust_range_mps",
    "gust_start_range_s",
    "gust_length_range_s",
)
#: and those that draw the start or add sensor noise
DRAW_KWARGS = (
    "init_speed_frac",
    "init_height_m",
    "init_x_m",
    "init_path_angle_rad",
    "obs_noise_std",
    "airflow_noise_std",
)


def frames_in(time_limit_s: float, control_hz: float) -> int:
    """Frames of 1/control_hz until the first frame boundary at or after ``time_limit_s``."""
    return int(math.ceil(time_limit_s * control_hz - 1e-9))


#: frames of a default episode (3 s at 59.94 Hz: 180); gym.make's TimeLimit uses it
DEFAULT_MAX_FRAMES = frames_in(EPISODE_TIME_LIMIT_S, FRAME_RATE_HZ)


#: GullLanding-v0's start (x', z) [m], buoy top (x', z) [m] and first alpha [rad]: the first and
#: last frames of the reference flight v1 (gull_env/data/reference_flight_v1.csv, a
#: reconstruction), pinned bit for bit so that v0 does not change with the reference flight v2
V0_START_M = (0.0, 1.5)
V0_BUOY_M = (4.783832517810818, 0.9364757901378411)
V0_ALPHA0_RAD = 0.38158501125816063


def _reference_points():
    return V0_START_M, V0_BUOY_M, V0_ALPHA0_RAD


#: physical upper bounds, shared by several keywords (docs/reference/gullanding-v0.md, "Argument ranges")
MAX_COEFFICIENT = 10.0  # C_l_max, C_d_max: the top of the paper's sweep grid (Sec. 3.2)
MAX_CD0 = 2.0  # parasitic drag coefficient: a flat plate broadside is about 1.2-2
MAX_SPEED_MPS = 100.0  # faster than any bird (a peregrine's stoop is about 90 m/s)
MAX_WIND_MPS = 30.0  # Beaufort 11 ("violent storm"); no gull lands in it
MAX_DISTANCE_M = 1000.0  # region, start offsets, water level: a landing approach, not a cross-country flight
MAX_TIME_S = 60.0  # episode time and gust timing: 20 times the 3 s episode
MAX_CONTROL_HZ = 1000.0  # a high-speed camera's frame rate
MAX_ALPHA_RATE_RADPS = 100.0  # pitching a wing through a full turn in 0.06 s
MAX_WING_LAG_S = 1.0  # a wing that takes a second to follow its command
MAX_CAPTURE_RADIUS_M = 2.0  # larger than a gull's wingspan (about 1.2 m)
MAX_REWARD_WEIGHT = 1e6  # keeps every weighted term finite

#: (lo, hi, lo_open) of every numeric keyword: [lo, hi], or (lo, hi] when lo_open
_NUMBER_RANGES = {
    "cl_max": (0.0, MAX_COEFFICIENT, False),
    "cd_max": (0.0, MAX_COEFFICIENT, False),
    "cd0": (0.0, MAX_CD0, False),
    "wing_lag_s": (0.0, MAX_WING_LAG_S, False),
    "wind_random_mps": (0.0, MAX_WIND_MPS, False),
    "init_speed_frac": (0.0, 1.0, False),  # and < 1 (checked below)
    "init_height_m": (0.0, MAX_DISTANCE_M, False),
    "init_x_m": (0.0, MAX_DISTANCE_M, False),
    "init_path_angle_rad": (0.0, math.pi, False),
    "gust_start_s": (0.0, MAX_TIME_S, False),
    "stall_speed_mps": (0.0, MAX_SPEED_MPS, False),
    "touchdown_speed_ref_mps": (0.0, MAX_SPEED_MPS, False),
    "control_hz": (0.0, MAX_CONTROL_HZ, True),
    "time_limit_s": (0.0, MAX_TIME_S, True),
    "max_alpha_rate_radps": (0.0, MAX_ALPHA_RATE_RADPS, True),
    "capture_radius_m": (0.0, MAX_CAPTURE_RADIUS_M, True),
    "safe_speed_mps": (0.0, MAX_SPEED_MPS, True),
    "x_back_m": (0.0, MAX_DISTANCE_M, True),
    "z_max_m": (0.0, MAX_DISTANCE_M, True),
    "v_max_mps": (0.0, MAX_SPEED_MPS, True),
    "gust_length_s": (0.0, MAX_TIME_S, True),
    "gust_mps": (-MAX_WIND_MPS, MAX_WIND_MPS, False),
    "water_z_m": (-MAX_DISTANCE_M, MAX_DISTANCE_M, False),
    **{name: (-math.pi, math.pi, False) for name in ("alpha_low_rad", "alpha_high_rad", "alpha0_rad")},
}
#: (bound, unit) of each component of the pair keywords: [-bound, bound]
_PAIR_BOUNDS = {
    "wind_mps": (MAX_WIND_MPS, "m/s"),
    "v0_mps": (MAX_SPEED_MPS, "m/s"),
    "buoy_m": (MAX_DISTANCE_M, "m"),
    "start_m": (MAX_DISTANCE_M, "m"),
}
#: keywords whose None means "from the reference flight"
_MAY_BE_NONE = ("alpha0_rad", "buoy_m", "start_m")


@dataclass(frozen=True)
class LandingConfig:
    """All keyword arguments of GullLanding-v0, validated (see the env docstring).

    GullLanding-v1's :class:`~gull_env.envs.config_v1.LandingConfigV1` extends it; the class
    attributes below name what differs between the versions.
    """

    version: ClassVar[int] = 0
    obs_names: ClassVar[tuple[str, ...]] = OBS_NAMES  # the observation's columns
    touchdown_fields: ClassVar[tuple[str, ...]] = TOUCHDOWN_FIELDS  # info["touchdown"]'s keys
    turbulence_levels: ClassVar[tuple[str, ...]] = TURBULENCE_LEVELS  # the choices of `turbulence`
    outcomes: ClassVar[tuple[str, ...]] = OUTCOMES_V0  # the outcomes an episode can have

    coefficients: str = "paper"
    cl_max: float = PAPER_FIT[0]
    cd_max: float = PAPER_FIT[1]
    cd0: float = 0.0
    control_hz: float = FRAME_RATE_HZ
    substeps: int = 2
    time_limit_s: float = EPISODE_TIME_LIMIT_S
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
        self._check_choices()
        self._check_numbers()
        self._check_pairs()
        self._check_noise()
        self._check_weights()
        if not isinstance(self.params, GullParams):
            raise ValueError(f"params must be a GullParams, got {type(self.params).__name__}")
        start, land, alpha0 = _reference_points()
        for name, default in (("start_m", start), ("buoy_m", land), ("alpha0_rad", alpha0)):
            if getattr(self, name) is None:
                self._set(name, default)
        self.check_start((*self.start_m, *self.v0_mps), self.buoy_m, "start_m/buoy_m/v0_mps")

    def _set(self, name: str, value) -> None:
        object.__setattr__(self, name, value)

    def _check_choices(self) -> None:
        for name, choices in (
            ("coefficients", ("paper", "flat_plate")),
            ("action_mode", ("alpha", "alpha_rate")),
        ):
            if getattr(self, name) not in choices:
                raise ValueError(
                    f"{name} must be one of {', '.join(map(repr, choices))}, "
                    f"got {excerpt(getattr(self, name))}"
                )
        if self.turbulence is not None and self.turbulence not in self.turbulence_levels:
            levels = ", ".join(map(repr, self.turbulence_levels))
            raise ValueError(f"turbulence must be None or one of {levels}, got {excerpt(self.turbulence)}")
        if not isinstance(self.somersault_terminates, (bool, np.bool_)):
            raise ValueError(
                f"somersault_terminates must be True or False, got {excerpt(self.somersault_terminates)}"
            )
        n = self.substeps
        if not (isinstance(n, (int, np.integer)) and not isinstance(n, bool) and 1 <= n <= 1000):
            raise ValueError(f"substeps must be an integer in [1, 1000], got {excerpt(n)}")
        self._set("substeps", int(n))

    def _check_numbers(self) -> None:
        for name, (lo, hi, lo_open) in _NUMBER_RANGES.items():
            value = getattr(self, name)
            if value is None and name in _MAY_BE_NONE:
                continue
            self._set(name, check_number(name, value, lo=lo, hi=hi, lo_open=lo_open))
        if not self.alpha_low_rad < self.alpha_high_rad:
            raise ValueError(
                f"alpha_low_rad must be < alpha_high_rad, got {self.alpha_low_rad} >= {self.alpha_high_rad}"
            )
        if self.init_speed_frac >= 1.0:
            raise ValueError(f"init_speed_frac must be < 1, got {self.init_speed_frac}")
        if self.wing_lag_s > 0 and self.action_mode != "alpha":
            raise ValueError(
                "wing_lag_s applies to action_mode='alpha' only "
                "(the rate limit is the wing model of 'alpha_rate')"
            )

    def _check_pairs(self) -> None:
        for name in ("wind_mps", "v0_mps", "buoy_m", "start_m"):
            v = getattr(self, name)
            if v is None and name in _MAY_BE_NONE:
                continue
            try:
                a, b = (float(c) for c in v)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be a pair of numbers, got {excerpt(v)}") from None
            if not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError(f"{name} must be finite, got {excerpt(v)}")
            bound, unit = _PAIR_BOUNDS[name]
            if max(abs(a), abs(b)) > bound:
                raise ValueError(
                    f"{name}: each component must lie in [-{bound:g}, {bound:g}] {unit}, got {excerpt(v)}"
                )
            self._set(name, (a, b))

    def _check_noise(self) -> None:
        n_obs = len(OBS_NAMES)
        sized = np.ndim(self.obs_noise_std) in (0, 1) and np.size(self.obs_noise_std) in (1, n_obs)
        noise = np.broadcast_to(np.asarray(self.obs_noise_std, dtype=np.float64), (n_obs,)) if sized else None
        if noise is None or not np.all(np.isfinite(noise)) or np.any(noise < 0):
            raise ValueError(
                f"obs_noise_std must be a number >= 0 or {n_obs} of them (one per observation), "
                f"got {excerpt(self.obs_noise_std)}"
            )
        self._set("obs_noise_std", tuple(float(v) for v in noise))

    def _check_weights(self) -> None:
        weights = dict(DEFAULT_REWARD_WEIGHTS)
        if self.reward_weights is not None:
            if not isinstance(self.reward_weights, dict):
                raise ValueError(
                    f"reward_weights must be a dict of {REWARD_TERMS}, got {excerpt(self.reward_weights)}"
                )
            unknown = set(self.reward_weights) - set(REWARD_TERMS)
            if unknown:
                raise ValueError(
                    f"reward_weights: unknown term(s) {excerpt(sorted(unknown))}; "
                    f"known: {', '.join(REWARD_TERMS)}"
                )
            for k, v in self.reward_weights.items():
                ok = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
                if not (ok and abs(v) <= MAX_REWARD_WEIGHT):
                    raise ValueError(
                        f"reward_weights[{excerpt(k)}] must be a number in [-{MAX_REWARD_WEIGHT:g}, "
                        f"{MAX_REWARD_WEIGHT:g}], got {excerpt(v)}"
                    )
                weights[k] = float(v)
        self._set("reward_weights", weights)

    @classmethod
    def from_kwargs(cls, **kwargs) -> LandingConfig:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(
                f"unknown keyword argument(s) {excerpt(unknown)}; see the GullLandingEnv docstring"
            )
        return cls(**kwargs)

    # ----- derived quantities -------------------------------------------------
    @property
    def frame_dt_s(self) -> float:
        return 1.0 / self.control_hz

    @property
    def max_frames(self) -> int:
        """Frames until truncation: the first frame boundary at or after time_limit_s."""
        return frames_in(self.time_limit_s, self.control_hz)

    @property
    def randomized(self) -> bool:
        return any(
            (
                self.init_speed_frac,
                self.init_height_m,
                self.init_x_m,
                self.init_path_angle_rad,
                self.wind_random_mps,
            )
        )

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
        return (
            spaces.Box(np.float32(a_lo), np.float32(a_hi), shape=(1,), dtype=np.float32),
            spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32),
        )

    def check_start(self, state, buoy, where: str) -> None:
        x, z, vx, vz = state[S_X], state[S_Z], state[S_VX], state[S_VZ]
        xb, zb = buoy
        if not (self.water_z_m < zb < self.z_max_m):
            raise ValueError(
                f"{where}: the buoy height must lie in (water_z_m, z_max_m) = ({self.water_z_m}, "
                f"{self.z_max_m}), got {zb}"
            )
        if not (self.water_z_m < z < self.z_max_m):
            raise ValueError(
                f"{where}: the start height must lie in (water_z_m, z_max_m) = ({self.water_z_m}, "
                f"{self.z_max_m}), got {z}"
            )
        if not (xb - self.x_back_m < x < xb + self.capture_radius_m):
            raise ValueError(
                f"{where}: the start x' must lie within x_back_m={self.x_back_m} before the buoy, got "
                f"x'={x}, buoy x'={xb}"
            )
        if not math.hypot(vx, vz) < self.v_max_mps:
            raise ValueError(f"{where}: the start speed must be below v_max_mps={self.v_max_mps}")

    #: the randomisation half-widths of the start, in the order of :meth:`drawn_start`'s ``u``
    START_BOX: ClassVar[tuple[str, ...]] = (
        "init_speed_frac",
        "init_path_angle_rad",
        "init_height_m",
        "init_x_m",
    )

    def drawn_start(self, u) -> tuple[float, float, float, float]:
        """(x, z, vx, vz) of the start drawn with the uniform numbers ``u`` in [-1, 1] (one per START_BOX).

        The arithmetic of :func:`gull_env.envs.batch.initial_state`: the speed scaled by
        1 + init_speed_frac u0, the path angle turned by init_path_angle_rad u1, the height and
        x' moved by init_height_m u2 and init_x_m u3.
        """
        x, z = self.start_m
        vx, vz = self.v0_mps
        speed = math.hypot(vx, vz) * (1.0 + self.init_speed_frac * u[0])
        gamma = math.atan2(vz, vx) + self.init_path_angle_rad * u[1]
        return (
            x + self.init_x_m * u[3],
            z + self.init_height_m * u[2],
            speed * math.cos(gamma),
            speed * math.sin(gamma),
        )

    def check_start_box(self, buoy=None, where: str = "") -> None:
        """ValueError unless every corner of the randomised start box passes :meth:`check_start`.

        Each randomisation half-width alone first (its message names that argument), then every
        corner of the whole box (naming all of them), against ``buoy`` (default ``buoy_m``), so that
        a configuration whose resets could fail part-way through a run is refused before it starts.
        ``where`` prefixes the message. Not called by GullLanding-v0's constructor (v0 is frozen:
        its resets check each drawn start); GullLanding-v1's and scenario files call it.
        """
        buoy = self.buoy_m if buoy is None else buoy
        names = [k for k, name in enumerate(self.START_BOX) if getattr(self, name)]
        prefix = f"{where}: " if where else ""
        for group in [[k] for k in names] + ([names] if len(names) > 1 else []):
            for signs in itertools.product((-1.0, 1.0), repeat=len(group)):
                u = [0.0] * len(self.START_BOX)
                for k, sign in zip(group, signs, strict=True):
                    u[k] = sign
                state = self.drawn_start(u)
                label = ", ".join(f"{self.START_BOX[k]}={getattr(self, self.START_BOX[k]):g}" for k in group)
                self.check_start(
                    state,
                    buoy,
                    f"{prefix}{label}: the random start box reaches x'={state[0]:.6g}, z={state[1]:.6g}, "
                    f"speed {math.hypot(state[2], state[3]):.6g} m/s",
                )

    def kernel_params(self) -> KernelParams:
        """The scalars of :func:`~gull_env.envs.kernel.frame_kernel`, by name."""
        return KernelParams(
            rate_mode=0.0 if self.action_mode == "alpha" else 1.0,
            action_low=float(np.float32(self.action_bounds[0])),
            action_high=float(np.float32(self.action_bounds[1])),
            alpha_low_rad=self.alpha_low_rad,
            alpha_high_rad=self.alpha_high_rad,
            max_alpha_rate_radps=self.max_alpha_rate_radps,
            wing_lag_s=self.wing_lag_s,
            model=float(PAPER if self.coefficients == "paper" else FLAT_PLATE),
            cl_max=self.cl_max,
            cd_max=self.cd_max,
            alpha_stall_rad=ALPHA_STALL_RAD,
            cd_parasitic=self.cd0,
            k_per_m=self.params.k_per_m,
            g_mps2=self.params.g_mps2,
            frame_dt_s=self.frame_dt_s,
            substeps=float(self.substeps),
            capture_radius_m=self.capture_radius_m,
            safe_speed_mps=self.safe_speed_mps,
            stall_speed_mps=self.stall_speed_mps,
            somersault_terminates=1.0 if self.somersault_terminates else 0.0,
            x_back_m=self.x_back_m,
            z_max_m=self.z_max_m,
            v_max_mps=self.v_max_mps,
            water_z_m=self.water_z_m,
            time_limit_s=self.time_limit_s,
            max_frames=float(self.max_frames),
            touchdown_speed_ref_mps=self.touchdown_speed_ref_mps,
        )

    def weights_array(self) -> np.ndarray:
        return np.array([self.reward_weights[k] for k in REWARD_TERMS])

    # ----- turbulence (Dryden, MIL-F-8785C low altitude) ----------------------
    def dryden(self) -> tuple[float, float, float, float]:
        """(sigma_u, sigma_w [m/s], L_u, L_w [m]) at the start height (floored at 10 ft)."""
        return dryden_parameters(self.turbulence, self.start_m[1] - self.water_z_m)

    def turbulence_sigma(self, offset, state) -> np.ndarray:
        """(sigma_u, sigma_w) [m/s] of an episode (its wind offset and start state); v0: the level's."""
        su, sw, _, _ = self.dryden()
        return np.array([su, sw])

    @property
    def sensor_noise_std(self) -> tuple[float, ...]:
        """The sensor noise std of every observation (v0: ``obs_noise_std``)."""
        return self.obs_noise_std
