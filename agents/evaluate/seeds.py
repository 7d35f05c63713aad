"""Several training seeds in `gull evaluate`: the model files of an agent, and each seed's metrics with
their IQM across seeds (a stratified bootstrap interval, as rliable;
:func:`agents.evaluate.stats.iqm_interval`).

``gull train --seeds K,...`` writes ``ALGO_ENVID_seedK.zip`` (+ .json); ``gull evaluate --model-dir``
evaluates every seed when there are two or more.
"""

from __future__ import annotations

from pathlib import Path

from ..loading import agent_model_files
from .stats import iqm_interval

__all__ = ["SEED_METRICS", "SEED_ORACLE_METRICS", "agent_model_files", "seed_models", "evaluate_seeds"]

#: the metrics reported for each training seed, and their IQM across seeds
SEED_METRICS = ("success_rate", "miss_median_m", "speed_median_mps")
#: with --oracle, also these of each seed's comparison (agents.evaluate.oracle_compare.compare_with_oracle)
SEED_ORACLE_METRICS = ("speed_regret_median_mps", "success_ratio")
#: and against the reference MPC, when it is evaluated (agents.evaluate.gap)
SEED_MPC_METRICS = ("speed_regret_vs_mpc_median_mps", "success_minus_mpc")


def seed_models(names, model_dir, env_id: str, allow_code: bool) -> dict:
    """{algo: {seed: (path, policy)}} for every agent of ``names`` with two or more seed files."""
    from ..hyperparams import ALGOS
    from ..loading import load_agent

    out = {}
    for name in names:
        if name not in ALGOS:
            continue
        _, seeds = agent_model_files(name, env_id, model_dir)
        if len(seeds) >= 2:
            out[name] = {
                k: (p, load_agent(name, p, allow_code=allow_code, env_id=env_id)) for k, p in seeds.items()
            }
    return out


def evaluate_seeds(models: dict, mains: dict, scenarios, boot: dict, *, run, metrics, compare, done) -> dict:
    """evaluation.json's ``seeds``: per agent, each seed's metrics per scenario and their IQM across seeds.

    ``models``: :func:`seed_models`; ``mains``: {algo: the file of its policy row}; ``run(policy,
    scenario)`` gives a run (or ``done[(algo, name)]``, the policy row's run, is reused when the
    seed's file is the policy's); ``metrics(run)`` its summary; ``compare(scenario_name, run)`` its
    ``vs_oracle`` dict or None. ``boot``: the bootstrap's seed and n_resamples.
    """
    out = {}
    for algo, by_seed in models.items():
        per_seed: dict = {}
        for k, (path, pol) in by_seed.items():
            per_seed[str(k)] = {}
            for sc in scenarios:
                reuse = Path(path) == Path(mains[algo]) and (algo, sc.name) in done
                r = done[(algo, sc.name)] if reuse else run(pol, sc)
                m = metrics(r)
                row = {key: m[key] for key in SEED_METRICS}
                vs = compare(sc.name, r)
                if vs is not None:
                    row.update(
                        {key: vs[key] for key in (*SEED_ORACLE_METRICS, *SEED_MPC_METRICS) if key in vs}
                    )
                per_seed[str(k)][sc.name] = row
        out[algo] = {
            "files": {str(k): str(p) for k, (p, _) in by_seed.items()},
            "policy_model": str(mains[algo]),
            "per_seed": per_seed,
            "iqm": {sc.name: _iqm_of(per_seed, sc.name, boot) for sc in scenarios},
            "interval_method": (
                "IQM: scipy.stats.trim_mean(0.25) of the per-seed values; 95 % stratified percentile "
                f"bootstrap over seeds (rliable), seed {boot['seed']}, {boot['n_resamples']} resamples"
            ),
        }
    return out


def _iqm_of(per_seed: dict, scenario: str, boot: dict) -> dict:
    """{metric: {iqm, ci95, n_seeds}} of one scenario, for every metric that each seed has."""
    out = {}
    for key in (*SEED_METRICS, *SEED_ORACLE_METRICS, *SEED_MPC_METRICS):
        values = [rows[scenario].get(key) for rows in per_seed.values()]
        if not values or any(v is None for v in values):
            continue
        value, ci = iqm_interval(values, seed=boot["seed"], n_resamples=boot["n_resamples"])
        out[key] = {"iqm": value, "ci95": list(ci), "n_seeds": len(values)}
    return out
