"""Moved to :mod:`gull_env.envs.landing_vector_env` (kept so that old imports work)."""

from gull_env.envs.landing_vector_env import *  # noqa: F401,F403
