"""Success by the episode's steady wind: where in a scenario a policy (or the oracle) fails.

Each episode of `gull evaluate`'s ``episodes/POLICY.SCENARIO.json`` (or of an ``oracle.json``) is
matched by its seed to the steady along-track wind w_x' the env drew for it (its ``wind_mps`` plus
the random offset; positive is a tailwind), read from the env's own seeded reset. Gusts and
turbulence are left out of the binning: they come on top of this wind.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["steady_wind_mps", "success_by_wind"]


def steady_wind_mps(env_id: str, env_kwargs: dict, seeds) -> np.ndarray:
    """The steady w_x' [m/s] of each seeded episode (seed None: the nominal start)."""
    from .agent_env import vector_env_class

    # the start and the offset are drawn first; turbulence and gusts (drawn after) are left out
    kwargs = {k: v for k, v in env_kwargs.items() if k != "turbulence" and not k.startswith("gust_")}
    seeds = [int(s) for s in seeds]
    venv = vector_env_class(env_id)(num_envs=len(seeds), **kwargs)
    venv.reset(seed=seeds)
    return np.asarray(venv.foresight_wind(1)[:, 0, 0], dtype=np.float64)


def success_by_wind(episodes_file, env_kwargs: dict, edges_mps) -> list[dict]:
    """Rows per wind bin [lo, hi) of ``edges_mps``: episodes, success rate and each outcome's rate."""
    path = Path(episodes_file)
    data = json.loads(path.read_text(encoding="utf-8"))
    rows = data["episodes"]
    if any(r["seed"] is None for r in rows):
        raise ValueError(f"{path}: a nominal scenario has one wind; nothing to break down")
    wind = steady_wind_mps(data["env_id"], env_kwargs, [r["seed"] for r in rows])
    success = np.array([bool(r["success"]) for r in rows])
    outcome = np.array([r["outcome"] for r in rows])
    edges = np.asarray(edges_mps, dtype=np.float64)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError(f"edges_mps must increase, got {edges_mps!r}")
    out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        inside = (wind >= lo) & ((wind < hi) | ((hi == edges[-1]) & (wind <= hi)))
        n = int(inside.sum())
        row = {"wind_lo_mps": float(lo), "wind_hi_mps": float(hi), "episodes": n}
        row["success_rate"] = float(success[inside].mean()) if n else None
        for name in sorted(set(outcome)):
            row[f"{name}_rate"] = float(np.mean(outcome[inside] == name)) if n else None
        out.append(row)
    return out
