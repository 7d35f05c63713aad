"""Moved to :mod:`gull_env.core.coefficients` (kept so that old imports work)."""

from gull_env.core.coefficients import *  # noqa: F401,F403
