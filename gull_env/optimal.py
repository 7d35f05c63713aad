"""Open-loop optimisation of alpha(t) for the slowest landing (a feasibility check)."""

from __future__ import annotations

import numpy as np


def min_touchdown_speed(n_knots: int = 8, span_s: float = 1.6, maxiter: int = 200, seed: int = 0, **env_kwargs) -> dict:
    """Slowest landing from the nominal start over piecewise-linear alpha(t) with ``n_knots`` knots.

    Differential evolution on touchdown speed [m/s], with a penalty of 5 + 10 * miss
    for episodes that do not land.
    """
    from scipy.optimize import differential_evolution

    from .env import GullLandingEnv

    env = GullLandingEnv(**env_kwargs)
    knots_t = np.linspace(0.0, span_s, n_knots)
    lo, hi = env.action_space.low[0], env.action_space.high[0]

    def episode(p):
        obs, _ = env.reset(options={"nominal": True})
        while True:
            t = env.config.time_limit_s - obs[5]
            obs, _, term, trunc, info = env.step(np.array([np.interp(t, knots_t, p)], np.float32))
            if term or trunc:
                return info

    def cost(p):
        info = episode(p)
        td = info["touchdown"]
        return td["speed_mps"] + (0.0 if info["outcome"] == "landed" else 5.0 + 10.0 * td["miss_distance_m"])

    res = differential_evolution(cost, [(lo, hi)] * n_knots, maxiter=maxiter, popsize=20, seed=seed, tol=1e-8)
    info = episode(res.x)
    return {"alpha_knots_rad": res.x.tolist(), "knot_times_s": knots_t.tolist(), "outcome": info["outcome"],
            **{k: v for k, v in info["touchdown"].items()}}
