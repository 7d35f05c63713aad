"""Moved to :mod:`gull_env.core.params` (kept so that old imports work)."""

from gull_env.core.params import *  # noqa: F401,F403
