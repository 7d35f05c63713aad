"""Training and loading of the SB3 agents (PPO, SAC) for GullLanding-v0.

Hyperparameters live in agents/hyperparams/{algo}.yml in rl-zoo3's format (keyed by
env id), so the same file drives `gull train` and `python -m rl_zoo3.train`.
"""

from __future__ import annotations

import ast
import math
import json
import platform
import time
from pathlib import Path

import numpy as np

__all__ = ["ALGOS", "load_hyperparams", "train", "load_agent", "AgentPolicy", "default_model_path", "make_agent_env",
           "wrapper_chain", "DEFAULT_WRAPPERS"]

ALGOS = ("ppo", "sac")
ENV_ID = "GullLanding-v0"
_HERE = Path(__file__).resolve().parent
_SB3_KEYS = {"n_envs", "n_timesteps", "policy", "env_wrapper", "env_kwargs", "normalize", "frame_stack", "callback",
             "noise_type", "noise_std"}
#: rl-zoo3's ``noise_type`` values (exploration noise added to off-policy actions, in [-1, 1] units)
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")


def _check_positive_int(name: str, value) -> None:
    """Raise ValueError naming ``name`` unless ``value`` is an integer >= 1 (bool is not)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")


def _check_algo(algo: str) -> str:
    if algo not in ALGOS:
        raise ValueError(f"--algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    return algo


def hyperparams_path(algo: str) -> Path:
    return _HERE / "hyperparams" / f"{_check_algo(algo)}.yml"


def default_model_path(algo: str) -> Path:
    return _HERE / "models" / f"{_check_algo(algo)}_{ENV_ID}.zip"


def load_hyperparams(algo: str, conf_file: str | Path | None = None) -> dict:
    """The ``GullLanding-v0`` entry of an rl-zoo3 hyperparameter file (default: the committed one)."""
    import yaml

    path = hyperparams_path(algo) if conf_file is None else Path(conf_file)
    if not path.is_file():
        raise FileNotFoundError(f"--conf-file {path}: no such file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict) or ENV_ID not in data:
        raise ValueError(f"{path}: no entry for {ENV_ID}")
    return dict(data[ENV_ID])


def _algo_kwargs(hp: dict, algo: str, n_actions: int) -> dict:
    kw = {k: v for k, v in hp.items() if k not in _SB3_KEYS}
    if isinstance(kw.get("policy_kwargs"), str):  # rl-zoo3 writes it as a Python expression
        kw["policy_kwargs"] = _eval_policy_kwargs(kw["policy_kwargs"])
    for key in _SCHEDULE_KEYS:
        if isinstance(kw.get(key), str):
            kw[key] = _linear_schedule(key, kw[key])
    noise = _action_noise(hp, algo, n_actions)
    if noise is not None:
        kw["action_noise"] = noise
    return kw


#: keys that rl-zoo3 lets be written "lin_<initial value>" (a linear decay to 0 over training)
_SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")


def _linear_schedule(key: str, text: str):
    from stable_baselines3.common.utils import LinearSchedule

    kind, _, value = text.partition("_")
    try:
        start = float(value)
    except ValueError:
        start = math.nan
    if kind != "lin" or not (math.isfinite(start) and start > 0):
        raise ValueError(f"{key} must be a number or 'lin_<positive number>' (rl-zoo3's linear schedule), got {text!r}")
    return LinearSchedule(start, 0.0, 1.0)  # SB3 passes the progress remaining, 1 -> 0


def _action_noise(hp: dict, algo: str, n_actions: int):
    """rl-zoo3's ``noise_type`` / ``noise_std`` as an SB3 action-noise object (None without them).

    SB3 gives each of several envs its own copy (``VectorizedActionNoise``) and resets a
    copy when its episode ends.
    """
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kind, std = hp.get("noise_type"), hp.get("noise_std")
    if kind is None:
        if std is not None:
            raise ValueError("noise_std is given without noise_type (one of " + ", ".join(NOISE_TYPES) + ")")
        return None
    if algo == "ppo":
        raise ValueError("noise_type: action noise is for off-policy algorithms (sac); PPO explores through its policy's std")
    name = kind.strip() if isinstance(kind, str) else None
    if name not in NOISE_TYPES:
        raise ValueError(f"noise_type must be one of {', '.join(NOISE_TYPES)}, got {kind!r}")
    if isinstance(std, bool) or not isinstance(std, (int, float)) or not (std > 0 and math.isfinite(std)):
        raise ValueError(f"noise_std must be a positive number when noise_type is given, got {std!r}")
    mean, sigma = np.zeros(n_actions), float(std) * np.ones(n_actions)
    cls = NormalActionNoise if name == "normal" else OrnsteinUhlenbeckActionNoise
    return cls(mean=mean, sigma=sigma)


def _eval_policy_kwargs(text: str) -> dict:
    tree = ast.parse(text, mode="eval")
    if not (isinstance(tree.body, ast.Call) and getattr(tree.body.func, "id", None) == "dict"):
        raise ValueError(f"policy_kwargs must look like dict(...), got {text!r}")
    return eval(compile(tree, "<policy_kwargs>", "eval"), {"__builtins__": {}}, {"dict": dict})  # literal dicts/lists only


#: the committed agents' chain; add "agents.wrappers.AccelerationObservation" before
#: ScaledObservation (in the YAML's env_wrapper) to let a policy sense the ground acceleration
DEFAULT_WRAPPERS = [{"gymnasium.wrappers.RescaleAction": {"min_action": -1.0, "max_action": 1.0}},
                    "agents.wrappers.ScaledObservation"]


def wrapper_chain(spec) -> list[tuple[type, dict]]:
    """rl-zoo3's ``env_wrapper`` entry (a name, or a list of names / {name: kwargs}) as (class, kwargs)."""
    import importlib

    from .wrappers import wrapper_specs

    chain = []
    for name, kwargs in wrapper_specs(spec):
        module, _, cls = name.rpartition(".")
        try:
            chain.append((getattr(importlib.import_module(module), cls), kwargs))
        except (ImportError, AttributeError, ValueError):
            raise ValueError(f"env_wrapper: cannot import {name!r}") from None
    return chain


def make_agent_env(env_kwargs: dict, seed: int | None = None, wrappers=None):
    """GullLanding-v0 with the agents' wrappers (default: :data:`DEFAULT_WRAPPERS`)."""
    import gymnasium as gym

    import gull_env  # noqa: F401  (registers the env)

    env = gym.make(ENV_ID, **env_kwargs)
    for cls, kwargs in wrapper_chain(DEFAULT_WRAPPERS if wrappers is None else wrappers):
        env = cls(env, **kwargs)
    if seed is not None:
        env.reset(seed=seed)
        env.action_space.seed(seed)
    return env


def train(algo: str, *, seed: int = 0, timesteps: int | None = None, out: str | Path | None = None,
          tensorboard: str | None = None, progress: bool = True, force: bool = False, verbose: int = 0,
          conf_file: str | Path | None = None, vec_env: str = "auto", eval_every: int | None = None,
          eval_episodes: int = 100, eval_scenario: str = "randomized", num_threads: int | None = None) -> Path:
    """Train ``algo`` from scratch; save ``out`` (.zip) and ``out`` with .json (exact config).

    ``eval_every``: every that many timesteps, evaluate the current model deterministically
    on the first ``eval_episodes`` episodes of ``eval_scenario`` and append a row to
    ``out`` with suffix .curve.csv (a diagnostic learning curve: it does not change the
    training, and its time is left out of ``wall_time_s``).

    ``num_threads``: PyTorch's intra-op threads (rl-zoo3's ``--num-threads``); None keeps
    PyTorch's default. The thread count can change the last bits of the float sums, so the
    count used is recorded in the JSON.

    ``vec_env``: "batched" collects through :class:`agents.batched.BatchedAgentVecEnv` (one
    kernel call per step), "dummy" through SB3's ``make_vec_env`` (what rl-zoo3 does); both
    give the same episodes, hence the same model. "auto" picks "batched" when the wrapper
    chain allows it.
    """
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.monitor import Monitor

    from .batched import BatchedAgentVecEnv, batchable

    _check_algo(algo)
    if num_threads is not None:
        _check_positive_int("--num-threads", num_threads)
    hp = load_hyperparams(algo, conf_file)
    env_kwargs = dict(hp.get("env_kwargs") or {})
    n_timesteps = int(hp["n_timesteps"] if timesteps is None else timesteps)
    if n_timesteps < 1:
        raise ValueError(f"--timesteps must be >= 1, got {timesteps}")
    out = Path(out) if out is not None else Path("runs") / f"{algo}_{ENV_ID}.zip"
    if out.suffix != ".zip":
        out = out.with_suffix(".zip")
    meta = out.with_suffix(".json")
    curve_path = out.with_suffix(".curve.csv") if eval_every is not None else None
    if eval_every is not None:
        for flag, value in (("--eval-every", eval_every), ("--eval-episodes", eval_episodes)):
            _check_positive_int(flag, value)
        from .scenarios import scenario_kwargs

        scenario_kwargs(eval_scenario)  # an unknown name fails here, before training
    for p in (out, meta) + ((curve_path,) if curve_path else ()):
        if p.exists() and not force:
            raise FileExistsError(f"{p}: exists; pass --force to replace it")
    out.parent.mkdir(parents=True, exist_ok=True)

    wrappers = hp.get("env_wrapper", DEFAULT_WRAPPERS)
    wrapper_chain(wrappers)  # fail early on a bad name
    n_envs = int(hp.get("n_envs", 1))
    if vec_env not in ("auto", "batched", "dummy"):
        raise ValueError(f"vec_env must be 'auto', 'batched' or 'dummy', got {vec_env!r}")
    if vec_env == "batched" or (vec_env == "auto" and batchable(wrappers)):  # same episodes as make_vec_env below, one kernel call per step
        venv = BatchedAgentVecEnv(n_envs, env_kwargs, wrappers)
        venv.seed(seed)
    else:
        venv = make_vec_env(lambda: Monitor(make_agent_env(env_kwargs, wrappers=wrappers)), n_envs=n_envs, seed=seed)
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    model = cls(hp["policy"], venv, seed=seed, verbose=verbose, tensorboard_log=tensorboard, device="cpu",
                **_algo_kwargs(hp, algo, int(np.prod(venv.action_space.shape))))
    curve = None
    if curve_path is not None:
        from gull_env.landing import LandingConfig

        cfg = LandingConfig.from_kwargs(**env_kwargs)
        curve = LearningCurveCallback(
            lambda m: _agent_policy(m, algo, cfg, wrappers),
            curve_path, int(eval_every), int(eval_episodes), eval_scenario)
    threads_before = torch.get_num_threads()
    t0 = time.perf_counter()
    try:
        if num_threads is not None:
            torch.set_num_threads(int(num_threads))  # restored below: train() leaves the process as it found it
        model.learn(total_timesteps=n_timesteps, progress_bar=progress, tb_log_name=f"{algo}_seed{seed}", callback=curve)
        wall = time.perf_counter() - t0 - (curve.eval_time_s if curve else 0.0)
        threads_used = torch.get_num_threads()
    finally:
        torch.set_num_threads(threads_before)
    model.save(out)
    venv.close()
    config = {
        "algo": algo, "env_id": ENV_ID, "seed": seed, "timesteps": n_timesteps, "wall_time_s": wall,
        "hyperparams_file": f"agents/hyperparams/{algo}.yml" if conf_file is None else str(conf_file), "hyperparams": hp, "env_kwargs": env_kwargs,
        "wrappers": wrappers, "vec_env": type(venv).__name__, "torch_threads": threads_used,
        "learning_curve": None if curve is None else {"file": curve_path.name, "every": int(eval_every),
                                                       "episodes": int(eval_episodes), "scenario": eval_scenario,
                                                       "eval_time_s": curve.eval_time_s},
        "versions": {"stable_baselines3": sb3.__version__, "torch": torch.__version__, "python": platform.python_version()},
    }
    meta.write_text(json.dumps(config, indent=2, default=str) + "\n", encoding="utf-8")
    return out


def LearningCurveCallback(make_policy, path, every: int, episodes: int, scenario: str):
    """An SB3 callback writing the landing metrics every ``every`` timesteps to ``path`` (CSV).

    The class is defined here so that importing this module does not import SB3.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class _LearningCurve(BaseCallback):
        """Every ``every`` timesteps, the landing metrics of the current model (deterministic)."""

        def __init__(self, make_policy, path: Path, every: int, episodes: int, scenario: str):
            super().__init__()
            self.make_policy, self.path, self.every = make_policy, Path(path), every
            self.episodes, self.scenario, self.eval_time_s, self._last = episodes, scenario, 0.0, None

        def _on_training_start(self) -> None:
            self.path.write_text("timesteps,train_wall_time_s,success_rate,miss_median_m,speed_median_mps\n")
            self._t0 = time.perf_counter()
            self._next = (self.num_timesteps // self.every + 1) * self.every
            self._due = False

        def _on_step(self) -> bool:
            if self.num_timesteps >= self._next:  # evaluate after the update that follows this step
                self._next = (self.num_timesteps // self.every + 1) * self.every
                self._due = True
            return True

        def _on_rollout_start(self) -> None:  # the previous rollout's update has been made
            if self._due:
                self.write_row()

        def _on_training_end(self) -> None:
            if self._due or self._last != self.num_timesteps:  # the final model, as saved
                self.write_row()

        def write_row(self) -> None:
            from .evaluation import run_episodes, summarise

            t = time.perf_counter()
            train_s = t - self._t0 - self.eval_time_s
            m = summarise(run_episodes(self.make_policy(self.model), self.scenario, self.episodes, record=False))
            self.eval_time_s += time.perf_counter() - t
            self._last, self._due = self.num_timesteps, False
            with self.path.open("a") as f:
                f.write(f"{self.num_timesteps},{train_s:.1f},{m['success_rate']:.4f},{m['miss_median_m']:.4f},"
                        f"{m['speed_median_mps']:.4f}\n")

    return _LearningCurve(make_policy, path, every, episodes, scenario)


class AgentPolicy:
    """An SB3 model behind the raw GullLanding-v0 interface: obs in, alpha [rad] out.

    Applies the training wrappers' transforms (the ground acceleration from the previous
    observation when the model was trained with it, scaled observations, actions in
    [-1, 1]) so it can be evaluated beside the hand-written policies. The previous raw
    observation is the recurrent ``state`` of SB3's ``predict``: pass back the state it
    returns, with ``episode_start`` (as ``evaluate_policy`` does). A frame whose time left
    equals the time limit also starts an episode.
    """

    def __init__(self, model, alpha_low_rad: float = -0.5, alpha_high_rad: float = 1.8, name: str = "agent",
                 time_limit_s: float = 3.0, wrappers=None):
        from .wrappers import chain_flags, wrapper_specs

        wrappers = DEFAULT_WRAPPERS if wrappers is None else wrappers
        flags = chain_flags(wrappers)
        self.uses_acceleration, self.scales_observation, self.rescales_action = (
            flags["acceleration"], flags["scaled"], flags["rescale"])
        n_obs = int(np.prod(model.observation_space.shape))
        if n_obs != (8 if self.uses_acceleration else 6):
            raise ValueError(f"{name}: the model observes {n_obs} numbers, but its wrappers "
                             f"{[n for n, _ in wrapper_specs(wrappers)]} give {8 if self.uses_acceleration else 6}")
        self.model = model
        self.name = name
        self.time_limit_s = float(time_limit_s)
        self._lo, self._hi = float(alpha_low_rad), float(alpha_high_rad)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        from .wrappers import agent_features

        raw = np.asarray(observation, dtype=np.float32)
        if raw.shape[-1] != 6:
            raise ValueError(f"observation must have 6 entries (GullLanding-v0), got shape {raw.shape}")
        prev = raw
        if self.uses_acceleration and state is not None:
            start = raw[..., 5:6] >= self.time_limit_s - 1e-6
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


def _agent_policy(model, algo: str, cfg, wrappers) -> AgentPolicy:
    """``model`` behind the raw interface of the env configured by ``cfg`` (a LandingConfig)."""
    return AgentPolicy(model, cfg.alpha_low_rad, cfg.alpha_high_rad, name=algo, time_limit_s=cfg.time_limit_s,
                       wrappers=wrappers)


def load_agent(algo: str, path: str | Path | None = None) -> AgentPolicy:
    """Load a saved agent (default: the committed model of ``algo``)."""
    import stable_baselines3 as sb3

    _check_algo(algo)
    path = default_model_path(algo) if path is None else Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no {algo} model file (train one with `gull train --algo {algo}`)")
    meta = path.with_suffix(".json")
    info = json.loads(meta.read_text()) if meta.exists() else {}
    env_kwargs = info.get("env_kwargs", {})
    wrappers = info.get("wrappers")
    if wrappers is None or any(isinstance(w, str) and "(" in w for w in wrappers):  # older files described them in prose
        wrappers = info.get("hyperparams", {}).get("env_wrapper")
    from gull_env.landing import LandingConfig

    cfg = LandingConfig.from_kwargs(**env_kwargs)
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    try:
        model = cls.load(path, device="cpu")
    except Exception as exc:  # a corrupt or foreign zip
        raise ValueError(f"{path}: cannot load as an SB3 {algo.upper()} model ({exc})") from None
    try:
        return _agent_policy(model, algo, cfg, wrappers)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
