"""Evaluation scenarios of the landing task, as GullLanding-v0 keyword arguments."""

from __future__ import annotations

import math

__all__ = ["SCENARIOS", "scenario_kwargs", "SCENARIO_SEEDS"]

#: keyword arguments on top of the env defaults
SCENARIOS: dict[str, dict] = {
    # the reference start in still air (reset with options={"nominal": True})
    "nominal": {},
    # initial speed +-10 %, height +-0.2 m, path angle +-3 deg
    "randomized": {"init_speed_frac": 0.10, "init_height_m": 0.2, "init_path_angle_rad": math.radians(3.0)},
    # randomized, plus a steady head- or tailwind of up to 1.5 m/s and light Dryden turbulence
    "windy": {
        "init_speed_frac": 0.10,
        "init_height_m": 0.2,
        "init_path_angle_rad": math.radians(3.0),
        "wind_random_mps": 1.5,
        "turbulence": "light",
    },
}
#: first seed of each scenario's evaluation episodes (episode k uses seed + k)
SCENARIO_SEEDS = {"nominal": 0, "randomized": 10_000, "windy": 20_000}


def scenario_kwargs(name: str) -> dict:
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}")
    return dict(SCENARIOS[name])
