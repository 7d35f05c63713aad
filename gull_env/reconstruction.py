"""Moved to :mod:`gull_env.paper.reference_flight` (kept so that old imports work)."""

from gull_env.paper.reference_flight import *  # noqa: F401,F403
