"""Moved to :mod:`gull_env.control.open_loop` (kept so that old imports work)."""

from gull_env.control.open_loop import *  # noqa: F401,F403
