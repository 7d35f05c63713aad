"""Moved to :mod:`gull_env.paper.sweep` (kept so that old imports work)."""

from gull_env.paper.sweep import *  # noqa: F401,F403
