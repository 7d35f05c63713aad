"""GullLanding-v0 as the agents see it: the env behind rl-zoo3's ``env_wrapper`` chain."""

from __future__ import annotations

import importlib

from gull_env import ENV_ID

__all__ = ["DEFAULT_WRAPPERS", "wrapper_chain", "make_agent_env"]


#: the committed agents' chain; add "agents.wrappers.AccelerationObservation" before
#: ScaledObservation (in the YAML's env_wrapper) to let a policy sense the ground acceleration
DEFAULT_WRAPPERS = [
    {"gymnasium.wrappers.RescaleAction": {"min_action": -1.0, "max_action": 1.0}},
    "agents.wrappers.ScaledObservation",
]


def wrapper_chain(spec) -> list[tuple[type, dict]]:
    """rl-zoo3's ``env_wrapper`` entry (a name, or a list of names / {name: kwargs}) as (class, kwargs)."""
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
