"""agents.breakdown: success by the episode's steady wind."""

import json

import numpy as np
import pytest

from agents.breakdown import steady_wind_mps, success_by_wind

KW = {"wind_mps": (-0.5, 0.0), "wind_random_mps": 1.0, "turbulence": "scene", "gust_range_mps": (-0.5, 0.5)}


def test_the_steady_wind_is_the_offset_the_env_drew_and_gusts_do_not_move_it():
    seeds = list(range(100, 140))
    w = steady_wind_mps("GullLanding-v1", KW, seeds)
    assert np.all((w >= -1.5) & (w <= 0.5)) and np.ptp(w) > 1.0
    # the same draw with neither turbulence nor gusts
    bare = {"wind_mps": (-0.5, 0.0), "wind_random_mps": 1.0}
    assert np.array_equal(w, steady_wind_mps("GullLanding-v1", bare, seeds))
    assert np.all(steady_wind_mps("GullLanding-v1", {"wind_mps": (0.7, 0.0)}, [1, 2]) == 0.7)


def test_success_by_wind_counts_every_episode_once(tmp_path):
    seeds = list(range(200, 230))
    w = steady_wind_mps("GullLanding-v1", KW, seeds)
    rows = [
        {"seed": s, "success": bool(x < -0.5), "outcome": "perched" if x < -0.5 else "struck"}
        for s, x in zip(seeds, w, strict=True)
    ]
    f = tmp_path / "ppo.windy.json"
    f.write_text(json.dumps({"env_id": "GullLanding-v1", "policy": "ppo", "episodes": rows}))
    table = success_by_wind(f, KW, [-1.5, -0.5, 0.5])
    assert sum(r["episodes"] for r in table) == len(seeds)
    assert table[0]["success_rate"] == 1.0 and table[1]["success_rate"] == 0.0
    assert table[1]["struck_rate"] == 1.0
    with pytest.raises(ValueError, match="edges_mps"):
        success_by_wind(f, KW, [0.5, -0.5])
