"""Numpy-batched vector version of GullLanding-v0 (Gymnasium 1.x `VectorEnv`)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..core.checks import check_positive_int
from .batch import LandingBatch, check_reset_options, parse_actions
from .config import LandingConfig
from .landing_env import GullLandingEnv
from .layout import FLYING, OUTCOMES, S_X, S_Z, TIME_LIMIT

__all__ = ["GullLandingVectorEnv"]


_AUTORESET_MODES = {mode.value: mode for mode in AutoresetMode}


class GullLandingVectorEnv(VectorEnv):
    """`num_envs` copies of GullLanding-v0 stepped together by one numba kernel.

    Same keyword arguments, spaces, rewards and outcomes as :class:`GullLandingEnv`
    (whose docstring is the specification), plus:

    - ``autoreset_mode`` (Gymnasium 1.x): ``NEXT_STEP`` (default; the step after an
      episode ends resets that sub-env, its action is ignored, reward 0, not
      terminated), ``SAME_STEP`` (the ending step resets it at once; its last
      observation and info are in ``info["final_obs"]`` / ``info["final_info"]``) or
      ``DISABLED`` (reset it yourself with ``reset(options={"reset_mask": mask})``);
    - ``max_episode_steps``: truncate after that many steps, as gym.make's TimeLimit
      does for the single env (``gym.make_vec`` passes the registered 180).

    ``reset(seed=s)`` seeds sub-env i with s + i, so N single envs seeded that way give
    identical episodes. Infos are dicts of arrays, each key ``k`` with a mask ``_k``,
    exactly as ``SyncVectorEnv`` builds them from the single envs' infos (tested with
    ``gymnasium.utils.env_match``). ``render()`` returns one frame per sub-env.
    """

    metadata = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "autoreset_modes": tuple(AutoresetMode),
        "render_modes": ["rgb_array"],
        "render_fps": 60,
    }
    #: the configuration (keyword arguments) of this version
    config_class = LandingConfig

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs,
    ):
        if isinstance(num_envs, bool) or not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"render_mode must be None or 'rgb_array' for the vector env, got {render_mode!r}"
            )
        mode = (
            _AUTORESET_MODES.get(autoreset_mode, autoreset_mode)
            if isinstance(autoreset_mode, str)
            else autoreset_mode
        )
        if not isinstance(mode, AutoresetMode):
            raise ValueError(
                f"autoreset_mode must be one of {', '.join(_AUTORESET_MODES)}, got {autoreset_mode!r}"
            )
        if max_episode_steps is not None:
            max_episode_steps = check_positive_int("max_episode_steps", max_episode_steps)
        self.num_envs = n = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.max_episode_steps = max_episode_steps
        self.config = cfg = self.config_class.from_kwargs(**kwargs)
        self.single_action_space, self.single_observation_space = cfg.spaces()
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._batch = LandingBatch(cfg, n, fresh_outputs=True)
        self._all = np.ones(n, bool)
        self._none = np.zeros(n, bool)
        self._autoreset = np.zeros(n, bool)
        self._steps = np.zeros(n, np.int64)
        self._rngs: list[np.random.Generator] = []
        self._last_obs = np.zeros((n, *self.single_observation_space.shape), np.float32)
        self._renderer = None
        self._trails: list[list[tuple[float, float]]] = [[] for _ in range(n)]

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

    def _reset_mask(self, mask) -> np.ndarray:
        """``options["reset_mask"]`` checked as SyncVectorEnv checks it."""
        if not isinstance(mask, np.ndarray):
            raise TypeError(f"options['reset_mask'] must be a numpy array, got {type(mask).__name__}")
        if mask.shape != (self.num_envs,):
            raise ValueError(f"options['reset_mask'] must have shape ({self.num_envs},), got {mask.shape}")
        if mask.dtype != np.bool_:
            raise TypeError(f"options['reset_mask'] must have dtype bool, got {mask.dtype}")
        if not mask.any():
            raise ValueError("options['reset_mask'] must have at least one True value")
        return mask.copy()

    def _reset_rows(self, rows: np.ndarray, options=None) -> None:
        b = self._batch
        idx = np.flatnonzero(rows)
        b.reset_rows(idx, self._rngs, options)
        self._autoreset[rows] = False
        self._steps[rows] = 0
        if self.render_mode is not None:
            for i in idx:
                self._trails[i] = [(b.state[i, S_X], b.state[i, S_Z])]

    def reset(self, *, seed=None, options=None):
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"reset options must be a dict or None, got {type(options).__name__} {options!r}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        options = check_reset_options(options, also_known=("reset_mask",))
        rows = self._all if mask is None else self._reset_mask(mask)
        if seed is not None or not self._rngs:
            self._seed(seed)
        self._reset_rows(rows, options)
        b = self._batch
        # sub-envs not in reset_mask keep the observation they last returned
        obs = b.add_noise(_rows_from(self._last_obs, b.obs, rows), np.flatnonzero(rows), self._rngs)
        self._last_obs = obs
        return obs.copy(), b.batch_info(b.outcome * 0, rows, self._none, self._none)

    def step(self, actions):
        if not self._rngs:
            raise ResetNeeded("Cannot call step() before calling reset()")
        a = parse_actions(actions, self.num_envs)
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise RuntimeError(
                f"sub-env(s) {np.flatnonzero(self._autoreset).tolist()} ended; with autoreset_mode "
                "DISABLED, reset them first: reset(options={'reset_mask': mask})"
            )
        b = self._batch
        b.step(a)
        reset_now = self._autoreset.copy() if mode == AutoresetMode.NEXT_STEP else self._none
        live = ~reset_now
        if self.config.turbulence is not None:
            b.advance_turbulence(np.flatnonzero(live), self._rngs)
        code = b.outcome.copy()
        self._steps += live
        truncated = code == TIME_LIMIT
        if self.max_episode_steps is not None:
            truncated |= live & (self._steps >= self.max_episode_steps)
        terminated = (code != FLYING) & (code != TIME_LIMIT)
        ended = live & (terminated | truncated | (code != FLYING))
        reward = b.reward.copy()
        if self.render_mode is not None:
            for i in np.flatnonzero(live):
                self._trails[i].append((float(b.state[i, S_X]), float(b.state[i, S_Z])))
        obs = b.obs.copy()
        if b.noisy:
            b.add_noise(obs, np.flatnonzero(live), self._rngs)
        if mode == AutoresetMode.NEXT_STEP:
            if reset_now.any():
                self._reset_rows(reset_now)
                code[reset_now] = FLYING
                reward[reset_now] = 0.0
                terminated[reset_now] = truncated[reset_now] = False
                self._fresh_rows(obs, reset_now)
            info = b.batch_info(code, self._all, live, ended & (code != FLYING), copy=False)
        elif mode == AutoresetMode.SAME_STEP and ended.any():
            final_info = b.batch_info(code, ended, ended, ended & (code != FLYING))
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended):
                final_obs[i] = obs[i].copy()
            self._reset_rows(ended)
            code[ended] = FLYING
            self._fresh_rows(obs, ended)
            info = b.batch_info(code, self._all, ~ended, self._none, copy=False)
            info.update(
                final_obs=final_obs, _final_obs=ended.copy(), final_info=final_info, _final_info=ended.copy()
            )
        else:
            info = b.batch_info(code, self._all, self._all, ended & (code != FLYING), copy=False)
        self._autoreset = terminated | truncated
        self._last_obs = obs  # never handed out: reset(reset_mask) returns it for the other sub-envs
        return obs.copy(), reward, terminated, truncated, info

    def _fresh_rows(self, obs: np.ndarray, rows: np.ndarray) -> None:
        """Put the just-reset ``rows``' observations (with their sensor noise) into ``obs``."""
        obs[rows] = self._batch.obs[rows]
        self._batch.add_noise(obs, np.flatnonzero(rows), self._rngs)

    # ---- read-only views of the simulation (copies; they draw nothing, change nothing) ----
    def sim_state(self) -> np.ndarray:
        """Every sub-env's true state, a copy (num_envs, 7): columns ``layout.STATE_FIELDS``.

        x_m, z_m, vx_mps, vz_mps, alpha_rad, t_s, frame (the observation is relative to the buoy
        top and carries the sensor noise; this is the state the kernel steps).
        """
        return self._batch.state.copy()

    def buoy_top(self) -> np.ndarray:
        """Every sub-env's buoy top (x, z) [m], a copy (num_envs, 2)."""
        return self._batch.buoy.copy()

    def frame_wind(self) -> np.ndarray:
        """The wind (w_x', w_z') [m/s] each sub-env was held over in its last frame (after reset: its
        first frame's), a copy (num_envs, 2)."""
        return self._batch.wind.copy()

    def foresight_wind(self, frames: int) -> np.ndarray:
        """The wind [m/s] each sub-env will be held over in its next ``frames`` frames, (num_envs, frames, 2).

        Foresight for planners (``gull oracle``): the turbulence realisation ahead, drawn from
        copies of the sub-envs' generators exactly as :meth:`step` will draw it, for a sub-env that
        keeps flying (one waiting for its autoreset starts a new episode instead). Nothing changes:
        the episodes go on as if it had not been called.
        """
        frames = check_positive_int("frames", frames)
        if not self._rngs:
            raise ResetNeeded("Cannot call foresight_wind() before calling reset()")
        return self._batch.wind_ahead(frames, self._rngs)

    def render(self):
        """A tuple of rgb_array frames, one per sub-env (None without a render_mode)."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from .rendering import Renderer

            self._renderer = Renderer(self.config, "rgb_array", self.metadata["render_fps"])
        b = self._batch
        # a sub-env shows its outcome while it waits for its reset (SAME_STEP has reset it already)
        ended = self._autoreset & (self.autoreset_mode != AutoresetMode.SAME_STEP)
        return tuple(
            self._renderer.draw(
                b.state[i],
                b.buoy[i],
                b.wind[i],
                self._trails[i],
                OUTCOMES[int(b.outcome[i])] if ended[i] else None,
            )
            for i in range(self.num_envs)
        )

    def close_extras(self, **kwargs):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _rows_from(obs: np.ndarray, fresh: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``obs`` with ``rows`` replaced by the fresh (reset) observations."""
    out = obs.copy()
    out[rows] = fresh[rows]
    return out


# keep the single env's docstring reachable from the vector env for help()
GullLandingVectorEnv.__doc__ += "\n\nSingle-environment specification:\n" + (GullLandingEnv.__doc__ or "")
