"""Numpy-batched vector version of GullLanding-v0 (Gymnasium 1.x `VectorEnv`)."""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .batch import LandingBatch
from .config import LandingConfig
from .landing_env import GullLandingEnv
from .layout import FLYING, S_T, TIME_LIMIT

__all__ = ["GullLandingVectorEnv"]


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
            raise ValueError(
                f"render_mode must be None or 'rgb_array' for the vector env, got {render_mode!r}"
            )
        self.num_envs = n = int(num_envs)
        self.render_mode = render_mode
        self.config = cfg = LandingConfig.from_kwargs(**kwargs)
        self.single_action_space, self.single_observation_space = cfg.spaces()
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._batch = LandingBatch(cfg, n)
        self._all = np.arange(n)
        self._autoreset = np.zeros(n, bool)
        self._rngs: list[np.random.Generator] = []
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

    def reset(self, *, seed=None, options=None):
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if seed is not None or not self._rngs:
            self._seed(seed)
        idx = self._all if mask is None else np.flatnonzero(np.asarray(mask, bool))
        b = self._batch
        b.reset_rows(idx, self._rngs, options)
        self._autoreset[idx] = False
        obs = b.add_noise(b.obs.copy(), idx, self._rngs)
        return obs, {"outcome": np.full(self.num_envs, "flying", dtype=object), "t_s": b.state[:, S_T].copy()}

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float64).reshape(-1)
        if a.size != self.num_envs:
            raise ValueError(
                f"actions must have {self.num_envs} entries (shape ({self.num_envs}, 1)), got "
                f"{np.shape(actions)}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError(
                f"actions must be finite; non-finite at sub-env(s) {np.flatnonzero(~np.isfinite(a)).tolist()}"
            )
        b = self._batch
        b.step(a)
        reset_now = np.flatnonzero(self._autoreset)
        live = np.flatnonzero(~self._autoreset)
        b.advance_turbulence(live, self._rngs)  # sub-envs being reset draw their reset instead
        code = b.outcome
        terminated = (code != FLYING) & (code != TIME_LIMIT)
        truncated = code == TIME_LIMIT
        reward = b.reward.copy()
        ended = code != FLYING
        if reset_now.size:
            # NEXT_STEP autoreset: these sub-envs ended last step; this step resets them
            b.reset_rows(reset_now, self._rngs)
            code[reset_now] = FLYING
            reward[reset_now] = 0.0
            terminated[reset_now] = truncated[reset_now] = ended[reset_now] = False
            b.terms[:, reset_now] = 0.0
        obs = b.add_noise(b.obs.copy(), live, self._rngs)
        b.add_noise(obs, reset_now, self._rngs)
        info = b.batch_info(code, ended)
        self._autoreset = ended
        return obs, reward, terminated, truncated, info

    def render(self):
        """rgb_array of sub-environment 0."""
        if self.render_mode is None:
            return None
        if self._render_env is None:
            from .rendering import Renderer

            self._render_env = Renderer(self.config, "rgb_array", self.metadata["render_fps"])
        b = self._batch
        return self._render_env.draw(b.state[0], b.buoy[0], b.wind[0], [])

    def close_extras(self, **kwargs):
        if self._render_env is not None:
            self._render_env.close()
            self._render_env = None


# keep the single env's docstring reachable from the vector env for help()
GullLandingVectorEnv.__doc__ += "\n\nSingle-environment specification:\n" + (GullLandingEnv.__doc__ or "")
