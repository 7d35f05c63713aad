"""Moved to :mod:`gull_env.paper.reproduce` (kept so that old imports work)."""

from gull_env.paper.reproduce import *  # noqa: F401,F403
