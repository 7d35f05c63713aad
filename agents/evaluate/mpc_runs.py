"""The causal MPC (:mod:`gull_env.control.mpc`) in ``gull evaluate``: its variants, its episodes in parallel.

A hand-written or learned policy flies all of a scenario's episodes in one batched env; the MPC
solves an optimisation every few frames, so each of its episodes is one job, flown by
:func:`agents.evaluate.episodes.run_episodes` in a one-env run with the episode's own seed (the
same episode as row k of the batched run: ``tests/test_mpc.py``), on ``workers`` processes or on
a Dask scheduler (:func:`gull_env.scale.engine.map_chunks`, as ``gull oracle --scheduler``). The
runs are merged back in episode order.

Variants (policy names of ``--policies``): :data:`MPC_VARIANTS`, the true model and the model
errors of the gap decomposition. In this point-mass model the mass enters only through
k = rho S / (2 M), so a mass error of +-5 % acts as C_l_max and C_d_max scaled by 1 / (1 +- 0.05).
"""

from __future__ import annotations

import dataclasses
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from gull_env.control.mpc import MPCOptions, MPCPolicy

from .episodes import run_episodes

__all__ = ["MPC_VARIANTS", "MPC_REFERENCE", "MPCRunner", "is_mpc", "merge_runs", "timing_summary"]

#: policy name -> what differs from the true model (MPCOptions fields)
MPC_VARIANTS = {
    "mpc": {},
    "mpc-coef+10": {"coef_scale": 1.1},
    "mpc-coef-10": {"coef_scale": 0.9},
    "mpc-mass+5": {"mass_scale": 1.05},
    "mpc-mass-5": {"mass_scale": 0.95},
    "mpc-still-air": {"wind_model": "still"},
}
#: the causal reference of the gap decomposition: the MPC with the true model
MPC_REFERENCE = "mpc"


def is_mpc(name: str) -> bool:
    return name in MPC_VARIANTS


def _one(job) -> dict:
    """One episode of the MPC: its run (run_episodes with one env) and its controller's timing."""
    sc, seed, opts, record = job
    policy = MPCPolicy(sc.kwargs(), opts, sc.env_id)
    run = run_episodes(policy, sc, 1, seed=seed, record=record)
    c = policy.controllers[0]
    run["mpc_timing"] = [
        {
            "frames": c.frame,
            "wall_s": float(np.sum(c.frame_s)),
            "cpu_s": float(np.sum(c.frame_cpu_s)),
            "replans": len(c.solve_s),
            "max_frame_s": float(np.max(c.frame_s)),
        }
    ]
    return run


def merge_runs(runs: list[dict]) -> dict:
    """One run of several runs' episodes, in order (the first run's config and names)."""
    first = runs[0]
    out = {k: first[k] for k in ("first_seed", "nominal", "config", "outcome_names")}
    for k in ("outcome", "success", "miss_distance_m", "speed_mps", "time_s", "return", "discounted_return"):
        out[k] = np.concatenate([np.asarray(r[k]) for r in runs])
    out["reward_terms"] = {
        k: np.concatenate([r["reward_terms"][k] for r in runs]) for k in first["reward_terms"]
    }
    for k in ("alpha_programs", "seeds", "mpc_timing"):
        out[k] = [x for r in runs for x in r[k]]
    traced = [r["traces"] for r in runs if r["traces"] is not None]
    out["traces"] = [t for tr in traced for t in tr] if traced else None
    return out


def timing_summary(run: dict) -> dict:
    """The controller's compute: per frame (all frames of all episodes) and per episode."""
    t = run["mpc_timing"]
    frames = sum(e["frames"] for e in t)
    return {
        "frames": frames,
        "wall_ms_per_frame": 1e3 * sum(e["wall_s"] for e in t) / frames,
        "cpu_ms_per_frame": 1e3 * sum(e["cpu_s"] for e in t) / frames,
        "cpu_s_per_episode_median": float(np.median([e["cpu_s"] for e in t])),
        "cpu_s_per_episode_max": float(np.max([e["cpu_s"] for e in t])),
        "max_frame_ms": 1e3 * float(np.max([e["max_frame_s"] for e in t])),
        "replans_per_episode_median": float(np.median([e["replans"] for e in t])),
        "note": "measured beside the other workers of the run; scripts/bench_mpc.py times one core",
    }


class MPCRunner:
    """An MPC variant that ``gull evaluate`` runs episode by episode in parallel (``run``)."""

    def __init__(self, name: str, opts: MPCOptions | None = None, workers: int | None = None, scheduler=None):
        if name not in MPC_VARIANTS:
            raise ValueError(f"unknown MPC variant {name!r}; known: {', '.join(MPC_VARIANTS)}")
        self.name = name
        self.opts = dataclasses.replace(opts or MPCOptions(), **MPC_VARIANTS[name])
        self.workers, self.scheduler = workers, scheduler

    def record(self) -> dict:
        return {"variant": self.name, **dataclasses.asdict(self.opts)}

    def run(self, sc, n_episodes: int, record, progress: bool = False) -> dict:
        """The scenario's first ``n_episodes`` episodes (seed + k), the first ``record`` traced."""
        n_traced = n_episodes if record is True else int(record)
        jobs = [(sc, sc.seed + k, self.opts, k < n_traced) for k in range(n_episodes)]
        if self.scheduler is not None:
            from gull_env.scale.engine import map_chunks

            runs = map_chunks(_one, jobs, self.scheduler, progress=progress, desc=f"{self.name} {sc.name}")
        else:
            workers = min(len(jobs), self.workers or len(os.sched_getaffinity(0)))
            if workers <= 1:
                runs = [_one(j) for j in jobs]
            else:
                with ProcessPoolExecutor(workers) as pool:
                    runs = list(pool.map(_one, jobs, chunksize=1))
        return merge_runs(runs)
