"""Training and loading of the SB3 agents (PPO, SAC) for GullLanding-v0.

Hyperparameters live in agents/hyperparams/{algo}.yml in rl-zoo3's format (keyed by
env id), so the same file drives `gull train` and `python -m rl_zoo3.train`.
"""

from __future__ import annotations

import ast
import json
import platform
import time
from pathlib import Path

import numpy as np

__all__ = ["ALGOS", "load_hyperparams", "train", "load_agent", "AgentPolicy", "default_model_path"]

ALGOS = ("ppo", "sac")
ENV_ID = "GullLanding-v0"
_HERE = Path(__file__).resolve().parent
_SB3_KEYS = {"n_envs", "n_timesteps", "policy", "env_wrapper", "env_kwargs", "normalize", "frame_stack", "callback"}


def _check_algo(algo: str) -> str:
    if algo not in ALGOS:
        raise ValueError(f"--algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    return algo


def hyperparams_path(algo: str) -> Path:
    return _HERE / "hyperparams" / f"{_check_algo(algo)}.yml"


def default_model_path(algo: str) -> Path:
    return _HERE / "models" / f"{_check_algo(algo)}_{ENV_ID}.zip"


def load_hyperparams(algo: str) -> dict:
    import yaml

    path = hyperparams_path(algo)
    data = yaml.safe_load(path.read_text())
    if ENV_ID not in data:
        raise ValueError(f"{path}: no entry for {ENV_ID}")
    return dict(data[ENV_ID])


def _algo_kwargs(hp: dict) -> dict:
    kw = {k: v for k, v in hp.items() if k not in _SB3_KEYS}
    if isinstance(kw.get("policy_kwargs"), str):  # rl-zoo3 writes it as a Python expression
        kw["policy_kwargs"] = _eval_policy_kwargs(kw["policy_kwargs"])
    return kw


def _eval_policy_kwargs(text: str) -> dict:
    tree = ast.parse(text, mode="eval")
    if not (isinstance(tree.body, ast.Call) and getattr(tree.body.func, "id", None) == "dict"):
        raise ValueError(f"policy_kwargs must look like dict(...), got {text!r}")
    return eval(compile(tree, "<policy_kwargs>", "eval"), {"__builtins__": {}}, {"dict": dict})  # literal dicts/lists only


def make_agent_env(env_kwargs: dict, seed: int | None = None):
    import gymnasium as gym

    import gull_env  # noqa: F401  (registers the env)

    from .wrappers import wrap_for_agent

    env = wrap_for_agent(gym.make(ENV_ID, **env_kwargs))
    if seed is not None:
        env.reset(seed=seed)
        env.action_space.seed(seed)
    return env


def train(algo: str, *, seed: int = 0, timesteps: int | None = None, out: str | Path | None = None,
          tensorboard: str | None = None, progress: bool = True, force: bool = False, verbose: int = 0) -> Path:
    """Train ``algo`` from scratch; save ``out`` (.zip) and ``out`` with .json (exact config)."""
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.monitor import Monitor

    _check_algo(algo)
    hp = load_hyperparams(algo)
    env_kwargs = dict(hp.get("env_kwargs") or {})
    n_timesteps = int(hp["n_timesteps"] if timesteps is None else timesteps)
    if n_timesteps < 1:
        raise ValueError(f"--timesteps must be >= 1, got {timesteps}")
    out = Path(out) if out is not None else Path("runs") / f"{algo}_{ENV_ID}.zip"
    if out.suffix != ".zip":
        out = out.with_suffix(".zip")
    meta = out.with_suffix(".json")
    for p in (out, meta):
        if p.exists() and not force:
            raise FileExistsError(f"{p}: exists; pass --force to replace it")
    out.parent.mkdir(parents=True, exist_ok=True)

    venv = make_vec_env(lambda: Monitor(make_agent_env(env_kwargs)), n_envs=int(hp.get("n_envs", 1)), seed=seed)
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    model = cls(hp["policy"], venv, seed=seed, verbose=verbose, tensorboard_log=tensorboard, device="cpu", **_algo_kwargs(hp))
    t0 = time.perf_counter()
    model.learn(total_timesteps=n_timesteps, progress_bar=progress, tb_log_name=f"{algo}_seed{seed}")
    wall = time.perf_counter() - t0
    model.save(out)
    venv.close()
    config = {
        "algo": algo, "env_id": ENV_ID, "seed": seed, "timesteps": n_timesteps, "wall_time_s": wall,
        "hyperparams_file": f"agents/hyperparams/{algo}.yml", "hyperparams": hp, "env_kwargs": env_kwargs,
        "wrappers": ["gymnasium.wrappers.RescaleAction(min_action=-1, max_action=1)", "agents.wrappers.ScaledObservation"],
        "versions": {"stable_baselines3": sb3.__version__, "torch": torch.__version__, "python": platform.python_version()},
    }
    meta.write_text(json.dumps(config, indent=2, default=str) + "\n", encoding="utf-8")
    return out


class AgentPolicy:
    """An SB3 model behind the raw GullLanding-v0 interface: obs in, alpha [rad] out.

    Applies the training wrappers' transforms (scaled observations, actions in
    [-1, 1]) so it can be evaluated beside the hand-written policies.
    """

    def __init__(self, model, alpha_low_rad: float = -0.5, alpha_high_rad: float = 1.8, name: str = "agent"):
        from .wrappers import OBS_SCALE

        self.model = model
        self.name = name
        self._scale = OBS_SCALE
        self._lo, self._hi = float(alpha_low_rad), float(alpha_high_rad)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32) / self._scale
        act, state = self.model.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)
        act = np.clip(np.asarray(act, dtype=np.float64), -1.0, 1.0)
        alpha = self._lo + 0.5 * (act + 1.0) * (self._hi - self._lo)
        return alpha.astype(np.float32), state


def load_agent(algo: str, path: str | Path | None = None) -> AgentPolicy:
    """Load a saved agent (default: the committed model of ``algo``)."""
    import stable_baselines3 as sb3

    _check_algo(algo)
    path = default_model_path(algo) if path is None else Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no {algo} model file (train one with `gull train --algo {algo}`)")
    meta = path.with_suffix(".json")
    env_kwargs = json.loads(meta.read_text()).get("env_kwargs", {}) if meta.exists() else {}
    from gull_env.landing import LandingConfig

    cfg = LandingConfig.from_kwargs(**env_kwargs)
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    try:
        model = cls.load(path, device="cpu")
    except Exception as exc:  # a corrupt or foreign zip
        raise ValueError(f"{path}: cannot load as an SB3 {algo.upper()} model ({exc})") from None
    return AgentPolicy(model, cfg.alpha_low_rad, cfg.alpha_high_rad, name=algo)
