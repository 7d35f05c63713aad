"""Wrappers between GullLanding-v0 and the SB3 agents (picklable, importable by rl-zoo3)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ScaledObservation", "OBS_SCALE", "wrap_for_agent"]

#: typical magnitudes of (x'-x'_b [m], z-z_b [m], v_x' [m/s], v_z [m/s], alpha [rad], time left [s])
OBS_SCALE = np.array([5.0, 1.0, 5.0, 2.0, 1.0, 3.0], dtype=np.float32)


class ScaledObservation(gym.ObservationWrapper):
    """Divide observations by fixed typical magnitudes (a fixed, stateless VecNormalize)."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        low, high = env.observation_space.low / OBS_SCALE, env.observation_space.high / OBS_SCALE
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

    def observation(self, observation):
        return (np.asarray(observation, dtype=np.float32) / OBS_SCALE).astype(np.float32)


def wrap_for_agent(env: gym.Env) -> gym.Env:
    """The agents' view: actions in [-1, 1] (RescaleAction) and scaled observations."""
    return ScaledObservation(gym.wrappers.RescaleAction(env, min_action=-1.0, max_action=1.0))
