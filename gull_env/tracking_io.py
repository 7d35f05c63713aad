"""Moved to :mod:`gull_env.field.track_files` (kept so that old imports work)."""

from gull_env.field.track_files import *  # noqa: F401,F403
