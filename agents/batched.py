"""Moved to :mod:`agents.sb3_vec_env` (kept so that old imports work)."""

from agents.sb3_vec_env import *  # noqa: F401,F403
