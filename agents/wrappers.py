"""Wrappers between GullLanding-v0 and the SB3 agents (picklable, importable by rl-zoo3).

The agents see, per frame, the env's six observations divided by fixed typical
magnitudes and, with :class:`AccelerationObservation`, the ground acceleration over
the last frame estimated from two successive velocity observations (what a bird's
vestibular sense, or an IMU, gives it). Acceleration reveals the aerodynamic force and
so the airspeed, which the env does not observe: in wind, a memoryless policy cannot
tell a head- from a tailwind. The same pure functions serve the wrappers (training)
and `agents.loading.AgentPolicy` (evaluation on the raw or batched env).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from gull_env.envs.layout import OBS_NAMES, OBS_TIME_LEFT, OBS_VX, OBS_VZ

__all__ = [
    "ScaledObservation",
    "AccelerationObservation",
    "OBS_SCALE",
    "ACCEL_SCALE_MPS2",
    "scale_observation",
    "ground_acceleration",
    "with_acceleration",
    "agent_features",
    "wrapper_specs",
    "chain_flags",
    "RESCALE",
    "ACCELERATION",
    "SCALED",
    "ACCELERATION_NAMES",
]

#: the wrapper names the agents' code understands (rl-zoo3 ``env_wrapper`` entries)
RESCALE = "gymnasium.wrappers.RescaleAction"
ACCELERATION = "agents.wrappers.AccelerationObservation"
SCALED = "agents.wrappers.ScaledObservation"

#: typical magnitude of each observation, by name
_TYPICAL = {
    "dx_buoy_m": 5.0,
    "dz_buoy_m": 1.0,
    "vx_mps": 5.0,
    "vz_mps": 2.0,
    "alpha_rad": 1.0,
    "time_left_s": 3.0,
}
OBS_SCALE = np.array([_TYPICAL[name] for name in OBS_NAMES], dtype=np.float32)
#: what AccelerationObservation appends: the ground acceleration over the last frame
ACCELERATION_NAMES = ("ax_mps2", "az_mps2")
#: typical magnitude of the ground acceleration (a_x', a_z) [m/s^2]
ACCEL_SCALE_MPS2 = np.array([10.0, 10.0], dtype=np.float32)
_N_OBS, _N_WITH_ACCEL = len(OBS_NAMES), len(OBS_NAMES) + len(ACCELERATION_NAMES)


def _scale_for(n: int) -> np.ndarray:
    if n == _N_OBS:
        return OBS_SCALE
    if n == _N_WITH_ACCEL:
        return np.concatenate([OBS_SCALE, ACCEL_SCALE_MPS2])
    raise ValueError(
        f"observation must have {_N_OBS} (GullLanding-v0) or {_N_WITH_ACCEL} (with acceleration) "
        f"entries, got {n}"
    )


def scale_observation(obs: np.ndarray) -> np.ndarray:
    """Observations (..., 6 or 8) divided by their typical magnitudes, float32."""
    obs = np.asarray(obs, dtype=np.float32)
    return (obs / _scale_for(obs.shape[-1])).astype(np.float32)


def ground_acceleration(obs: np.ndarray, prev_obs: np.ndarray) -> np.ndarray:
    """(a_x', a_z) [m/s^2] between two successive raw observations (..., 6).

    The frame length is the drop in the observed time left; where it is not positive
    (first frame of an episode) the estimate is zero.
    """
    obs = np.asarray(obs, dtype=np.float64)
    prev = np.asarray(prev_obs, dtype=np.float64)
    t_left = slice(OBS_TIME_LEFT, OBS_TIME_LEFT + 1)
    velocity = [OBS_VX, OBS_VZ]
    dt = prev[..., t_left] - obs[..., t_left]  # [s]
    ok = dt > 1e-6
    return np.where(ok, (obs[..., velocity] - prev[..., velocity]) / np.where(ok, dt, 1.0), 0.0)


def with_acceleration(obs: np.ndarray, prev_obs: np.ndarray) -> np.ndarray:
    """Raw observation (..., 6) followed by the ground acceleration (..., 2), float32."""
    return np.concatenate(
        [np.asarray(obs, dtype=np.float64), ground_acceleration(obs, prev_obs)], axis=-1
    ).astype(np.float32)


def agent_features(obs: np.ndarray, prev_obs: np.ndarray, *, acceleration: bool, scaled: bool) -> np.ndarray:
    """What a policy behind the wrapper chain sees, from raw observations (..., 6)."""
    out = with_acceleration(obs, prev_obs) if acceleration else np.asarray(obs, np.float32)
    return scale_observation(out) if scaled else out


def wrapper_specs(spec) -> list[tuple[str, dict]]:
    """rl-zoo3's ``env_wrapper`` entry (a name, or a list of names / {name: kwargs}) as (name, kwargs)."""
    items = [] if spec is None else ([spec] if isinstance(spec, (str, dict)) else list(spec))
    out = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            name, kwargs = next(iter(item.items()))
            out.append((name, dict(kwargs or {})))
        else:
            raise ValueError(f"env_wrapper: each entry must be a name or {{name: kwargs}}, got {item!r}")
    return out


def chain_flags(spec) -> dict:
    """Which of the agents' transforms a wrapper chain applies."""
    names = [n for n, _ in wrapper_specs(spec)]
    return {"rescale": RESCALE in names, "acceleration": ACCELERATION in names, "scaled": SCALED in names}


class ScaledObservation(gym.ObservationWrapper):
    """Divide observations by fixed typical magnitudes (a fixed, stateless VecNormalize)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        scale = _scale_for(env.observation_space.shape[-1])
        low, high = env.observation_space.low / scale, env.observation_space.high / scale
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

    def observation(self, observation):
        return scale_observation(observation)


class AccelerationObservation(gym.Wrapper):
    """Append the ground acceleration over the last frame, (a_x', a_z) [m/s^2], to the observation.

    Zero on the first frame of an episode. Bounds: a velocity change of at most
    2 (v_max + 1) m/s within one frame.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        space = env.observation_space
        if space.shape != (_N_OBS,):
            raise ValueError(
                f"AccelerationObservation wraps GullLanding-v0's ({_N_OBS},) observation, got {space.shape}"
            )
        cfg = env.unwrapped.config
        a_max = 2.0 * (cfg.v_max_mps + 1.0) / cfg.frame_dt_s  # [m/s^2]
        low = np.concatenate([space.low, [-a_max, -a_max]]).astype(np.float32)
        high = np.concatenate([space.high, [a_max, a_max]]).astype(np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._prev = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._prev = np.asarray(obs, dtype=np.float32).copy()
        return with_acceleration(obs, obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        out = with_acceleration(obs, self._prev)
        self._prev = np.asarray(obs, dtype=np.float32).copy()
        return out, reward, terminated, truncated, info
