"""Numpy-batched vector version of GullLanding-v0 (Gymnasium 1.x `VectorEnv`)."""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .env import GullLandingEnv
from .landing import (
    FLYING, OUTCOMES, REWARD_TERMS, TIME_LIMIT, TOUCHDOWN_FIELDS, LandingConfig, advance_turbulence,
    frame_kernel, frame_kernel_parallel, frame_wind, initial_state, write_obs,
)

__all__ = ["GullLandingVectorEnv"]

_PARALLEL_FROM = 256  # batches at least this large use the multi-threaded kernel
_OUTCOME_NAMES = np.array(OUTCOMES, dtype=object)


class GullLandingVectorEnv(VectorEnv):
    """`num_envs` copies of GullLanding-v0 stepped together by one numba kernel.

    Same keyword arguments, spaces, rewards and outcomes as :class:`GullLandingEnv`
    (whose docstring is the specification). Autoreset follows Gymnasium 1.x's
    default, ``AutoresetMode.NEXT_STEP``: the step after an episode ends resets
    that sub-environment (its action is ignored; reward 0, not terminated).
    ``reset(seed=s)`` seeds sub-environment i with s + i, so N single envs seeded
    that way give identical episodes. Infos are dicts of arrays; ``touchdown`` is
    present with a mask ``_touchdown`` marking the sub-environments whose episode
    ended at this step.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"], "render_fps": 60}

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, **kwargs):
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array' for the vector env, got {render_mode!r}")
        self.num_envs = n = int(num_envs)
        self.render_mode = render_mode
        self.config = cfg = LandingConfig.from_kwargs(**kwargs)
        self.single_action_space, self.single_observation_space = cfg.spaces()
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._kernel = frame_kernel_parallel if n >= _PARALLEL_FROM else frame_kernel
        self._kcfg = cfg.kernel_config()
        self._weights = cfg.weights_array()
        self._noise = np.array(cfg.obs_noise_std)
        self._noisy = bool(np.any(self._noise > 0))
        # reset draws no random number when nothing is randomised: then resets are vectorised
        self._draws_on_reset = cfg.randomized or cfg.turbulence is not None
        self._state = np.zeros((n, 7))
        self._buoy = np.zeros((n, 2))
        self._action = np.zeros(n)
        self._wind = np.zeros((n, 2))
        self._offset = np.zeros((n, 2))
        self._turb = np.zeros((n, 2))
        self._outcome = np.zeros(n, np.int64)
        self._touchdown = np.zeros((n, 7))
        self._terms = np.zeros((n, len(REWARD_TERMS)))
        self._reward = np.zeros(n)
        self._obs = np.zeros((n, 6), np.float32)
        self._autoreset = np.zeros(n, bool)
        self._rngs: list[np.random.Generator] = []
        self._nominal = None
        self._render_env = None

    # ------------------------------------------------------------------
    def _seed(self, seed):
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed must be None, an int or {n} seeds, got {len(seeds)}")
        self._rngs = [seeding.np_random(s)[0] for s in seeds]

    def _reset_envs(self, idx: np.ndarray, options=None) -> None:
        cfg = self.config
        if idx.size == 0:
            return
        if not self._draws_on_reset and not options:
            if self._nominal is None:
                self._nominal = initial_state(cfg, None, {"nominal": True})
            state, buoy, offset, turb = self._nominal
            self._state[idx] = state
            self._buoy[idx] = buoy
            self._offset[idx] = offset
            self._turb[idx] = turb
        else:
            for i in idx:
                state, buoy, offset, turb = initial_state(cfg, self._rngs[i], options)
                self._state[i], self._buoy[i], self._offset[i], self._turb[i] = state, buoy, offset, turb
        self._wind[idx] = frame_wind(cfg, np.zeros(idx.size), self._offset[idx], self._turb[idx])
        for i in idx:
            write_obs(self._state, self._buoy, self._kcfg, i, self._obs)

    def _observe(self, obs: np.ndarray, idx=None) -> np.ndarray:
        if self._noisy:
            rows = range(self.num_envs) if idx is None else idx
            lo, hi = self.single_observation_space.low, self.single_observation_space.high
            for i in rows:
                obs[i] = np.clip(obs[i] + (self._noise * self._rngs[i].normal(size=6)).astype(np.float32), lo, hi)
        return obs

    def reset(self, *, seed=None, options=None):
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if seed is not None or not self._rngs:
            self._seed(seed)
        idx = np.arange(self.num_envs) if mask is None else np.flatnonzero(np.asarray(mask, bool))
        self._reset_envs(idx, options)
        self._autoreset[idx] = False
        obs = self._obs.copy()
        self._observe(obs, idx)
        return obs, {"outcome": np.full(self.num_envs, "flying", dtype=object), "t_s": self._state[:, 5].copy()}

    def step(self, actions):
        cfg = self.config
        a = np.asarray(actions, dtype=np.float64).reshape(-1)
        if a.size != self.num_envs:
            raise ValueError(f"actions must have {self.num_envs} entries (shape ({self.num_envs}, 1)), got {np.shape(actions)}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"actions must be finite; non-finite at sub-env(s) {np.flatnonzero(~np.isfinite(a)).tolist()}")
        self._action[:] = a
        if cfg.time_varying_wind:
            self._wind[:] = frame_wind(cfg, self._state[:, 5], self._offset, self._turb)
        self._kernel(self._state, self._buoy, self._action, self._wind, self._kcfg, self._weights,
                     self._outcome, self._touchdown, self._terms, self._reward, self._obs)
        reset_now = np.flatnonzero(self._autoreset)
        if cfg.turbulence is not None:  # sub-envs being reset draw their reset instead
            live = np.flatnonzero(~self._autoreset)
            noise = np.stack([self._rngs[i].normal(size=2) for i in live]) if live.size else np.zeros((0, 2))
            self._turb[live] = advance_turbulence(cfg, self._turb[live], noise)
        code = self._outcome
        terminated = (code != FLYING) & (code != TIME_LIMIT)
        truncated = code == TIME_LIMIT
        reward = self._reward.copy()
        ended = code != FLYING
        if reset_now.size:
            # NEXT_STEP autoreset: these sub-envs ended last step; this step resets them
            self._reset_envs(reset_now)
            code[reset_now] = FLYING
            reward[reset_now] = 0.0
            terminated[reset_now] = truncated[reset_now] = ended[reset_now] = False
            self._terms[reset_now] = 0.0
        obs = self._obs.copy()
        if self._noisy:
            live = np.setdiff1d(np.arange(self.num_envs), reset_now)
            self._observe(obs, live)
            self._observe(obs, reset_now)
        info = {
            "outcome": _OUTCOME_NAMES[code],
            "t_s": self._state[:, 5].copy(),
            "reward_terms": {name: self._terms[:, m].copy() for m, name in enumerate(REWARD_TERMS)},
        }
        if ended.any():
            td = {name: np.where(ended, self._touchdown[:, m], 0.0) for m, name in enumerate(TOUCHDOWN_FIELDS)}
            td["success"] = ended & (self._touchdown[:, 6] > 0.0)
            info["touchdown"] = td
            info["_touchdown"] = ended.copy()
        self._autoreset = ended
        return obs, reward, terminated, truncated, info

    def render(self):
        """rgb_array of sub-environment 0."""
        if self.render_mode is None:
            return None
        if self._render_env is None:
            from .rendering import Renderer

            self._render_env = Renderer(self.config, "rgb_array", self.metadata["render_fps"])
        return self._render_env.draw(self._state[0], self._buoy[0], self._wind[0], [])

    def close_extras(self, **kwargs):
        if self._render_env is not None:
            self._render_env.close()
            self._render_env = None


# keep the single env's docstring reachable from the vector env for help()
GullLandingVectorEnv.__doc__ += "\n\nSingle-environment specification:\n" + (GullLandingEnv.__doc__ or "")
