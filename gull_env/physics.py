"""Moved to :mod:`gull_env.core.physics` (kept so that old imports work)."""

from gull_env.core.physics import *  # noqa: F401,F403
