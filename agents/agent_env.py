"""The GullLanding envs as the agents see them: the env behind rl-zoo3's ``env_wrapper`` chain.

``env_wrapper`` names come from hyperparameter files and from a model's .json: data. Without
``allow_code`` only the wrapper classes of :data:`SAFE_WRAPPER_MODULES` are accepted, so a
name in a file cannot import and call arbitrary code.
"""

from __future__ import annotations

import importlib
import warnings

from gull_env import ENV_ID
from gull_env.envs.config import WIND_KWARGS

__all__ = [
    "DEFAULT_WRAPPERS",
    "SAFE_WRAPPER_MODULES",
    "WIND_KEYS",
    "still_air",
    "wrapper_chain",
    "make_agent_env",
]


#: the committed agents' chain; add "agents.wrappers.AccelerationObservation" before
#: ScaledObservation (in the YAML's env_wrapper) to let a policy sense the ground acceleration
#: Gymnasium's warning when a Box's float64 bounds are stored as float32
PRECISION_WARNING = r".*precision lowered by casting to float32"
DEFAULT_WRAPPERS = [
    {"gymnasium.wrappers.RescaleAction": {"min_action": -1.0, "max_action": 1.0}},
    "agents.wrappers.ScaledObservation",
]
#: the env keywords that make wind (steady, random, turbulence, gusts)
WIND_KEYS = WIND_KWARGS


def still_air(env_kwargs: dict) -> dict:
    """``env_kwargs`` without the wind keys (:data:`WIND_KEYS`)."""
    return {k: v for k, v in env_kwargs.items() if k not in WIND_KEYS}


#: the modules whose public ``gymnasium.Wrapper`` classes an ``env_wrapper`` may name without allow_code
SAFE_WRAPPER_MODULES = ("agents.wrappers", "gymnasium.wrappers")


def wrapper_chain(spec, *, allow_code: bool = False) -> list[tuple[type, dict]]:
    """rl-zoo3's ``env_wrapper`` entry (a name, or a list of names / {name: kwargs}) as (class, kwargs).

    ``allow_code``: accept any importable ``module.name`` (it runs that module's code), as rl-zoo3 does.
    """
    from .wrappers import wrapper_specs

    return [(_wrapper_class(name, allow_code), kwargs) for name, kwargs in wrapper_specs(spec)]


def _wrapper_class(name, allow_code: bool):
    """The class ``name`` ("module.Class") names; ValueError naming env_wrapper if it is not allowed."""
    import gymnasium as gym

    module, _, attr = str(name).rpartition(".")
    refused = ValueError(
        f"env_wrapper: {name!r} is not a public gymnasium.Wrapper class of "
        f"{' or '.join(SAFE_WRAPPER_MODULES)}; other names need allow_code=True "
        "(--allow-code, which runs code from the file)"
    )
    if not allow_code and (module not in SAFE_WRAPPER_MODULES or not attr or attr.startswith("_")):
        raise refused
    try:
        cls = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError, ValueError, TypeError):
        raise ValueError(f"env_wrapper: cannot import {name!r}") from None
    if not allow_code and not (isinstance(cls, type) and issubclass(cls, gym.Wrapper)):
        raise refused
    return cls


def make_agent_env(
    env_kwargs: dict,
    seed: int | None = None,
    wrappers=None,
    *,
    allow_code: bool = False,
    env_id: str = ENV_ID,
):
    """The env ``env_id`` (default GullLanding-v0) with the agents' wrappers (:data:`DEFAULT_WRAPPERS`)."""
    import gymnasium as gym

    import gull_env  # noqa: F401  (registers the env)

    chain = wrapper_chain(DEFAULT_WRAPPERS if wrappers is None else wrappers, allow_code=allow_code)
    env = gym.make(env_id, **env_kwargs)
    for cls, kwargs in chain:
        with warnings.catch_warnings():
            # RescaleAction's bounds arrive as Python floats (float64) for the env's float32 Box;
            # Gymnasium warns that their precision is lowered, which is exact for -1 and 1
            warnings.filterwarnings("ignore", message=PRECISION_WARNING, category=UserWarning)
            env = cls(env, **kwargs)
    if seed is not None:
        env.reset(seed=seed)
        env.action_space.seed(seed)
    return env
