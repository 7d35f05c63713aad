"""Policies that land GullLanding-v0: the seagull's replay, hand-written baselines, SB3 agents.

The hand-written policies (`seagull`, `glide`, `flare`) need only numpy; SB3 and
torch are imported by `agents.training` and `agents.evaluation` when used.
"""

from .policies import FlarePolicy, GlidePolicy, SeagullReplayPolicy, make_policy
from .scenarios import SCENARIOS, scenario_kwargs

__all__ = ["SeagullReplayPolicy", "GlidePolicy", "FlarePolicy", "make_policy", "SCENARIOS", "scenario_kwargs"]
