"""The agents' hyperparameters: rl-zoo3 YAML files read into SB3 constructor arguments.

Hyperparameters live in agents/hyperparams/{algo}.yml in rl-zoo3's format (keyed by
env id), so the same file drives `gull train` and `python -m rl_zoo3.train`.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np

from gull_env import ENV_ID

__all__ = [
    "ALGOS",
    "ENV_ID",
    "NOISE_TYPES",
    "check_algo",
    "hyperparams_path",
    "load_hyperparams",
    "algo_kwargs",
]

ALGOS = ("ppo", "sac")
_HERE = Path(__file__).resolve().parent
_SB3_KEYS = {
    "n_envs",
    "n_timesteps",
    "policy",
    "env_wrapper",
    "env_kwargs",
    "normalize",
    "frame_stack",
    "callback",
    "noise_type",
    "noise_std",
}
#: rl-zoo3's ``noise_type`` values (exploration noise added to off-policy actions, in [-1, 1] units)
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")


def check_algo(algo: str) -> str:
    if algo not in ALGOS:
        raise ValueError(f"--algo must be one of {', '.join(ALGOS)}, got {algo!r}")
    return algo


def hyperparams_path(algo: str) -> Path:
    return _HERE / "hyperparams" / f"{check_algo(algo)}.yml"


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


def algo_kwargs(hp: dict, algo: str, n_actions: int) -> dict:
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
        raise ValueError(
            f"{key} must be a number or 'lin_<positive number>' (rl-zoo3's linear schedule), got {text!r}"
        )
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
        raise ValueError(
            "noise_type: action noise is for off-policy algorithms (sac); PPO explores through its "
            "policy's std"
        )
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
    return eval(
        compile(tree, "<policy_kwargs>", "eval"), {"__builtins__": {}}, {"dict": dict}
    )  # literal dicts/lists only
