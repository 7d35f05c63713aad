"""Moved to :mod:`gull_env.core.flight` (kept so that old imports work)."""

from gull_env.core.flight import *  # noqa: F401,F403
