"""Open-loop search over alpha(t) programs in one episode, with foresight (best found).

An episode of GullLanding-v0 with a given seed is deterministic once the actions are
fixed (the start, the wind and the turbulence are drawn from the seed, not from the
actions), so an open-loop program is judged against the episode's known future. The
search below is not exhaustive: what it returns is the best program found, a lower
estimate of the foresight optimum, not a proven bound. Programs are piecewise linear in
episode time (``n_knots`` knots over ``span_s``, held after). A differential evolution
population is evaluated as one batch of the vector env, so a generation costs one
batched episode.
"""

from __future__ import annotations

import numpy as np

from ..envs.layout import OBS_TIME_LEFT

__all__ = ["alpha_program", "run_programs", "best_open_loop", "min_touchdown_speed"]

MISS_PENALTY = 5.0  # [m/s] added to the cost of an episode that does not land ...
MISS_WEIGHT = 10.0  # [m/s per m] ... plus this times its miss distance


def alpha_program(knots_t: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """alpha [rad] of each program (``values``: (n_knots, S)) at episode times ``t`` (S,) [s]."""
    knots_t = np.asarray(knots_t, dtype=np.float64)
    tt = np.clip(t, knots_t[0], knots_t[-1])
    j = np.clip(np.searchsorted(knots_t, tt) - 1, 0, knots_t.size - 2)
    w = (tt - knots_t[j]) / (knots_t[j + 1] - knots_t[j])
    cols = np.arange(values.shape[1])
    return values[j, cols] * (1.0 - w) + values[j + 1, cols] * w


def run_programs(venv, knots_t, values, seed=None, options=None) -> dict:
    """Fly S alpha programs in an S-wide vector env, every sub-env reset with the same ``seed``.

    Returns arrays (S,): ``cost`` (speed [m/s], plus MISS_PENALTY + MISS_WEIGHT * miss if
    not landed), ``success``, ``landed``, ``speed_mps``, ``miss_distance_m``, ``outcome``.
    """
    values = np.asarray(values, dtype=np.float64)
    s = values.shape[1]
    if s != venv.num_envs:
        raise ValueError(f"values must have {venv.num_envs} columns (one per sub-env), got {s}")
    obs, _ = venv.reset(seed=None if seed is None else [int(seed)] * s, options=options)
    t_limit = venv.config.time_limit_s
    live = np.ones(s, bool)
    out = {
        "speed_mps": np.zeros(s),
        "miss_distance_m": np.zeros(s),
        "success": np.zeros(s, bool),
        "outcome": np.empty(s, dtype=object),
    }
    for _ in range(venv.config.max_frames + 1):
        a = alpha_program(knots_t, values, t_limit - obs[:, OBS_TIME_LEFT].astype(np.float64))
        obs, _, term, trunc, info = venv.step(a.reshape(s, 1))
        ended = live & (term | trunc)
        if ended.any():
            td = info["touchdown"]
            for k in ("speed_mps", "miss_distance_m", "success"):
                out[k][ended] = td[k][ended]
            out["outcome"][ended] = info["outcome"][ended]
            live &= ~ended
        if not live.any():
            break
    out["landed"] = out["outcome"] == "landed"
    out["cost"] = out["speed_mps"] + np.where(
        out["landed"], 0.0, MISS_PENALTY + MISS_WEIGHT * out["miss_distance_m"]
    )
    return out


def best_open_loop(
    env_kwargs: dict | None = None,
    seed: int | None = None,
    options: dict | None = None,
    *,
    n_knots: int = 8,
    span_s: float = 2.0,
    popsize: int = 20,
    maxiter: int = 100,
    de_seed: int = 0,
) -> dict:
    """Slowest landing over alpha programs for one episode (seeded start, wind and turbulence).

    Differential evolution on the cost of :func:`run_programs`. ``success`` True proves
    that a successful landing exists; False means none was found (not a proof that none
    exists).
    """
    from scipy.optimize import differential_evolution

    from ..envs.landing_vector_env import GullLandingVectorEnv

    for name, value, lo in (("n_knots", n_knots, 2), ("popsize", popsize, 1), ("maxiter", maxiter, 1)):
        if not (isinstance(value, (int, np.integer)) and value >= lo):
            raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
    if not span_s > 0:
        raise ValueError(f"span_s must be > 0 [s], got {span_s!r}")
    env_kwargs = dict(env_kwargs or {})
    knots_t = np.linspace(0.0, float(span_s), n_knots)
    venv = GullLandingVectorEnv(num_envs=popsize * n_knots, **env_kwargs)
    lo, hi = float(venv.single_action_space.low[0]), float(venv.single_action_space.high[0])
    res = differential_evolution(
        lambda p: run_programs(venv, knots_t, p, seed, options)["cost"],
        [(lo, hi)] * n_knots,
        popsize=popsize,
        maxiter=maxiter,
        vectorized=True,
        updating="deferred",
        seed=de_seed,
        tol=1e-8,
        polish=False,
    )
    best = run_programs(
        GullLandingVectorEnv(num_envs=1, **env_kwargs), knots_t, res.x.reshape(n_knots, 1), seed, options
    )
    return {
        "alpha_knots_rad": res.x.tolist(),
        "knot_times_s": knots_t.tolist(),
        "outcome": str(best["outcome"][0]),
        "success": bool(best["success"][0]),
        "speed_mps": float(best["speed_mps"][0]),
        "miss_distance_m": float(best["miss_distance_m"][0]),
        "cost": float(best["cost"][0]),
    }


def min_touchdown_speed(
    n_knots: int = 8, span_s: float = 1.6, maxiter: int = 200, seed: int = 0, **env_kwargs
) -> dict:
    """Slowest landing from the nominal start, still air (see :func:`best_open_loop`)."""
    return best_open_loop(
        env_kwargs, None, {"nominal": True}, n_knots=n_knots, span_s=span_s, maxiter=maxiter, de_seed=seed
    )
