"""Loading a saved agent, and the SB3 model behind the raw env interface (:class:`AgentPolicy`).

Evaluation imports this module, never :mod:`agents.training`.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gull_env.core.constants import EPISODE_TIME_LIMIT_S
from gull_env.envs.layout import OBS_NAMES, OBS_TIME_LEFT

from .agent_env import DEFAULT_WRAPPERS
from .hyperparams import ENV_ID, check_algo
from .wrappers import ACCELERATION_NAMES

__all__ = ["AgentPolicy", "agent_policy", "load_agent", "default_model_path"]

_HERE = Path(__file__).resolve().parent


def default_model_path(algo: str) -> Path:
    return _HERE / "models" / f"{check_algo(algo)}_{ENV_ID}.zip"


class AgentPolicy:
    """An SB3 model behind the raw GullLanding-v0 interface: obs in, alpha [rad] out.

    Applies the training wrappers' transforms (the ground acceleration from the previous
    observation when the model was trained with it, scaled observations, actions in
    [-1, 1]) so it can be evaluated beside the hand-written policies. The previous raw
    observation is the recurrent ``state`` of SB3's ``predict``: pass back the state it
    returns, with ``episode_start`` (as ``evaluate_policy`` does). A frame whose time left
    equals the time limit also starts an episode.
    """

    def __init__(
        self,
        model,
        alpha_low_rad: float = -0.5,
        alpha_high_rad: float = 1.8,
        name: str = "agent",
        time_limit_s: float = EPISODE_TIME_LIMIT_S,
        wrappers=None,
    ):
        from .wrappers import chain_flags, wrapper_specs

        wrappers = DEFAULT_WRAPPERS if wrappers is None else wrappers
        flags = chain_flags(wrappers)
        self.uses_acceleration, self.scales_observation, self.rescales_action = (
            flags["acceleration"],
            flags["scaled"],
            flags["rescale"],
        )
        n_obs = int(np.prod(model.observation_space.shape))
        wanted = len(OBS_NAMES) + (len(ACCELERATION_NAMES) if self.uses_acceleration else 0)
        if n_obs != wanted:
            raise ValueError(
                f"{name}: the model observes {n_obs} numbers, but its wrappers "
                f"{[n for n, _ in wrapper_specs(wrappers)]} give {wanted}"
            )
        self.model = model
        self.name = name
        self.time_limit_s = float(time_limit_s)
        self._lo, self._hi = float(alpha_low_rad), float(alpha_high_rad)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        from .wrappers import agent_features

        raw = np.asarray(observation, dtype=np.float32)
        if raw.shape[-1] != len(OBS_NAMES):
            raise ValueError(
                f"observation must have {len(OBS_NAMES)} entries (GullLanding-v0), got shape {raw.shape}"
            )
        prev = raw
        if self.uses_acceleration and state is not None:
            start = raw[..., OBS_TIME_LEFT : OBS_TIME_LEFT + 1] >= self.time_limit_s - 1e-6
            if episode_start is not None:
                start = start | np.asarray(episode_start, bool).reshape(raw.shape[:-1] + (1,))
            prev = np.where(start, raw, np.asarray(state, dtype=np.float32).reshape(raw.shape))
        obs = agent_features(raw, prev, acceleration=self.uses_acceleration, scaled=self.scales_observation)
        act, _ = self.model.predict(obs, deterministic=deterministic)
        act = np.asarray(act, dtype=np.float64)
        if self.rescales_action:
            alpha = self._lo + 0.5 * (np.clip(act, -1.0, 1.0) + 1.0) * (self._hi - self._lo)
        else:
            alpha = np.clip(act, self._lo, self._hi)
        return alpha.astype(np.float32), (raw.copy() if self.uses_acceleration else state)


def agent_policy(model, algo: str, cfg, wrappers) -> AgentPolicy:
    """``model`` behind the raw interface of the env configured by ``cfg`` (a LandingConfig)."""
    return AgentPolicy(
        model,
        cfg.alpha_low_rad,
        cfg.alpha_high_rad,
        name=algo,
        time_limit_s=cfg.time_limit_s,
        wrappers=wrappers,
    )


def load_agent(algo: str, path: str | Path | None = None) -> AgentPolicy:
    """Load a saved agent (default: the committed model of ``algo``)."""
    import stable_baselines3 as sb3

    check_algo(algo)
    path = default_model_path(algo) if path is None else Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no {algo} model file (train one with `gull train --algo {algo}`)")
    meta = path.with_suffix(".json")
    info = json.loads(meta.read_text()) if meta.exists() else {}
    env_kwargs = info.get("env_kwargs", {})
    wrappers = info.get("wrappers")
    from gull_env.envs.config import LandingConfig

    cfg = LandingConfig.from_kwargs(**env_kwargs)
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    try:
        model = cls.load(path, device="cpu")
    except Exception as exc:  # a corrupt or foreign zip
        raise ValueError(f"{path}: cannot load as an SB3 {algo.upper()} model ({exc})") from None
    try:
        return agent_policy(model, algo, cfg, wrappers)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
