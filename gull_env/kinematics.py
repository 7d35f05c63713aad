"""Moved to :mod:`gull_env.field` (kept so that old imports work)."""

from gull_env.field import *  # noqa: F401,F403
