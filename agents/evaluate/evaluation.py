"""`gull evaluate`: landing accuracy of every policy in every scenario, with intervals, per-episode
records, the regret against the Oracle (foresight, best found) and the spread over training seeds.

The protocol (docs/how-to/train-evaluate.md, "Evaluation protocol"): up to :data:`MAX_EPISODES` episodes per
scenario, all of a policy's episodes in one batched vector env; success rates with Wilson
intervals, medians with seeded percentile bootstrap intervals (:mod:`agents.evaluate.stats`); every episode
written to ``episodes/POLICY.SCENARIO.json`` with the commands it flew (``gull oracle
--warm-start-from`` reads it); ``--oracle DIR`` (:mod:`agents.evaluate.oracle_compare`); and for
``ALGO_ENVID_seedK.zip`` models, each seed and the IQM across seeds.
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

import numpy as np

from gull_env import ENV_ID
from gull_env.core.outputs import check_dir_target, dumps_json, staged_dir
from gull_env.envs.policies import HAND_POLICIES, make_policy, reference_flight_for
from gull_env.envs.registration import vector_env_class
from gull_env.envs.scenarios import select_scenarios

from ..torch_threads import torch_threads
from . import report as eval_report
from .episodes import (
    REWARD_KWARGS,
    V0_OUTCOME_RATES,
    check_episodes,
    reported_outcomes,
    run_episodes,
    summarise,
)
from .gap import gap_rows, reference_record
from .mpc_runs import MPC_REFERENCE, MPC_VARIANTS, MPCRunner, is_mpc, timing_summary
from .oracle_compare import compare_with_oracle, nominal_program, oracle_row, oracles_for, search_warning
from .report import FLARE_ALPHA_RAD, FULL_FLARE_ALPHA_RAD, markdown_table
from .seeds import agent_model_files, evaluate_seeds, seed_models
from .stats import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED

__all__ = [
    "evaluate",
    "run_episodes",
    "POLICY_NAMES",
    "METRICS",
    "MAX_EPISODES",
    "flare_onset_s",
    "default_policies",
    "reported_outcomes",
    "agent_model_files",
    "summarise",
    "check_episodes",
    "REWARD_KWARGS",
    "V0_OUTCOME_RATES",
]

POLICY_NAMES = ("seagull", "ppo", "sac", "glide", "flare")
METRICS = (
    "success_rate",
    "landed_rate",
    "ditched_rate",
    "overshot_rate",
    "miss_median_m",
    "miss_p95_m",
    "speed_median_mps",
    "n_episodes",
)
#: GullLanding-v0's table columns, frozen with its evaluation table (tests/test_pins.py); its outcome
#: rates are :data:`agents.evaluate.episodes.V0_OUTCOME_RATES`
V0_TABLE_OUTCOMES = ("landed", "ditched", "overshot")
OUTPUT_FILES = (
    "evaluation.json",
    "evaluation.md",
    "alpha_traces.png",
    "trajectories.png",
    "distributions.png",
    "strategies.json",
    "gap.png",
    "episodes/*.json",  # one per policy and scenario: episodes/POLICY.SCENARIO.json
)
#: the most episodes per scenario that ``gull evaluate`` runs (each policy's in one vector env)
MAX_EPISODES = 1000
#: the episodes per run whose (t, alpha, x, z) traces are kept: the figures draw the first 5
TRACED_EPISODES = 5


def check_evaluation_size(episodes, scenarios) -> None:
    """At most :data:`MAX_EPISODES` per scenario: ``--episodes``, or each scenario's own number."""
    if episodes is not None:
        check_episodes(episodes)
        if episodes > MAX_EPISODES:
            raise ValueError(
                f"--episodes {episodes}: gull evaluate runs at most {MAX_EPISODES} episodes per scenario"
            )
        return
    for sc in scenarios:
        if sc.episodes > MAX_EPISODES:
            raise ValueError(
                f"{sc.file}: episodes {sc.episodes}: gull evaluate runs at most {MAX_EPISODES} per "
                f"scenario; give --episodes {MAX_EPISODES} or fewer"
            )


def default_policies(env_id: str = ENV_ID) -> tuple[str, ...]:
    """The policies ``gull evaluate`` runs by default: the hand-written ones, and every agent
    with a committed model for ``env_id`` (ALGO_ENVID.zip or ALGO_ENVID_seedK.zip in agents/models;
    GullLanding-v0: all of :data:`POLICY_NAMES`)."""
    return tuple(n for n in POLICY_NAMES if n in HAND_POLICIES or agent_model_files(n, env_id)[0].exists())


def resolve_policies(
    names, model_dir=None, *, allow_code: bool = False, env_id: str = ENV_ID, mpc: dict | None = None
) -> dict:
    """{name: policy}: hand-written ones by name, agents from ``model_dir`` (:func:`agent_model_files`),
    MPC variants (:data:`~agents.evaluate.mpc_runs.MPC_VARIANTS`) as :class:`MPCRunner` of ``mpc``
    (its keyword arguments: ``opts``, ``workers``, ``scheduler``)."""
    from ..hyperparams import ALGOS
    from ..loading import load_agent

    out = {}
    for name in names:
        if name in HAND_POLICIES:
            out[name] = make_policy(name, env_id=env_id)
        elif is_mpc(name):
            out[name] = MPCRunner(name, **(mpc or {}))
        elif name in ALGOS:
            path = agent_model_files(name, env_id, model_dir)[0]
            out[name] = load_agent(name, path, allow_code=allow_code, env_id=env_id)
        else:
            known = ", ".join((*POLICY_NAMES, *MPC_VARIANTS))
            raise ValueError(f"unknown policy {name!r}; known: {known}")
    return out


def flare_onset_s(trace, level_rad: float = FLARE_ALPHA_RAD) -> float | None:
    """First time [s] alpha exceeds ``level_rad`` in a (t, alpha, x, z) trace."""
    for t, a, _, _ in trace:
        if a > level_rad:
            return t
    return None


def strategy(trace) -> dict:
    """Numbers that describe a nominal episode's alpha strategy."""
    arr = np.array(trace)
    onset = flare_onset_s(trace)
    before = arr[arr[:, 0] <= (onset if onset is not None else arr[-1, 0]), 1]
    # sample k holds alpha over the frame (t[k-1], t[k]] that ends at t[k]
    above = arr[1:, 1] > FULL_FLARE_ALPHA_RAD
    return {
        "flare_onset_s": onset,
        "alpha_mean_before_flare_rad": float(np.mean(before)),
        "alpha_max_rad": float(arr[:, 1].max()),
        "episode_end_s": float(arr[-1, 0]),
        "full_flare_s": flare_onset_s(trace, FULL_FLARE_ALPHA_RAD),
        "time_above_full_flare_s": float(np.sum(np.diff(arr[:, 0])[above])),
    }


def evaluate(
    out_dir,
    policies=None,
    scenarios=None,
    episodes: int | None = None,
    *,
    env_id: str | None = None,
    scenario_files=(),
    model_dir=None,
    oracle_dir=None,
    force: bool = False,
    progress: bool = True,
    figures: bool = True,
    allow_code: bool = False,
    bootstrap_seed: int = BOOTSTRAP_SEED,
    n_resamples: int = BOOTSTRAP_RESAMPLES,
    mpc: dict | None = None,
) -> dict:
    """Evaluate ``policies`` in ``scenarios`` of ``env_id``; write the results and figures into ``out_dir``.

    ``scenarios``: built-in names of ``env_id`` or :class:`~gull_env.envs.scenarios.Scenario` objects;
    ``scenario_files``: YAML scenario files (:func:`gull_env.envs.scenarios.select_scenarios` picks the
    env id and the defaults: every built-in scenario unless files are given). ``policies`` None:
    :func:`default_policies`. ``episodes`` None: each scenario's own number; at most
    :data:`MAX_EPISODES` either way.

    ``oracle_dir``: a directory of oracle.json files (:mod:`agents.evaluate.oracle_compare`): an oracle
    row per scenario it covers and each policy's per-episode regret. ``model_dir`` (default
    agents/models) with ``ALGO_ENVID_seedK.zip`` files of two or more seeds: each seed is
    evaluated too, and the IQM across seeds reported. Bootstraps use ``bootstrap_seed`` and
    ``n_resamples`` (recorded).

    The outputs are staged beside ``out_dir`` and renamed into place at the end
    (:mod:`gull_env.core.outputs`): an existing ``out_dir`` is refused before any work
    unless ``force``, and replaced only when the run has finished. ``allow_code``: the models'
    .json may name any wrapper class (:func:`agents.loading.load_agent`; runs code).

    ``mpc``: the MPC variants' settings (:class:`~agents.evaluate.mpc_runs.MPCRunner`'s ``opts``,
    ``workers``, ``scheduler``). With the reference MPC and an oracle, evaluation.json adds each
    policy's ``vs_mpc`` and the ``gap`` decomposition (:mod:`agents.evaluate.gap`).
    """
    if episodes is not None:
        check_episodes(episodes)
    env_id, chosen = select_scenarios(scenarios, scenario_files, env_id)
    check_evaluation_size(episodes, chosen)
    out = Path(out_dir)
    where = f"--out {out}"
    check_dir_target(out, force, where=where, names=OUTPUT_FILES)  # before loading any model
    oracles, notes = ({}, [])
    if oracle_dir is not None:
        oracles, notes = oracles_for(oracle_dir, env_id, chosen)
    names = default_policies(env_id) if policies is None else policies
    if any(is_mpc(n) for n in names) and env_id != "GullLanding-v1":
        raise ValueError(f"--policies: the MPC controls GullLanding-v1 (it senses the airflow), not {env_id}")
    resolved = resolve_policies(names, model_dir, allow_code=allow_code, env_id=env_id, mpc=mpc)
    models = seed_models(resolved, model_dir, env_id, allow_code)
    mains = {name: agent_model_files(name, env_id, model_dir)[0] for name in models}
    setup = {"oracles": oracles, "seed_models": models, "mains": mains, "notes": list(notes), "out": out}
    boot = {"seed": bootstrap_seed, "n_resamples": n_resamples}
    t0 = time.perf_counter()
    with staged_dir(out, force=force, where=where, names=OUTPUT_FILES) as tmp:
        done = _evaluate_into(tmp, resolved, chosen, episodes, progress, figures, setup, boot)
    return {
        "env_id": env_id,
        "scenarios": {sc.name: sc.record() for sc in chosen},
        **done,
        "wall_time_s": time.perf_counter() - t0,
    }


def _run(pol, sc, episodes, record):
    try:
        if isinstance(pol, MPCRunner):
            return pol.run(sc, sc.episodes if episodes is None else episodes, record)
        return run_episodes(pol, sc, episodes, record=record)
    except ValueError as exc:
        raise ValueError(f"scenario {sc.name} of {sc.env_id} ({sc.file}): {exc}") from None


def _evaluate_into(out: Path, resolved: dict, scenarios, episodes, progress, figures, setup, boot) -> dict:
    """Run every policy in every scenario; write the results, episodes and figures into ``out`` (staging)."""
    from tqdm.auto import tqdm

    oracles = setup["oracles"]
    warnings_ = list(setup["notes"])
    results, intervals, runs = {}, {}, {}
    n_runs = (len(resolved) + sum(len(m) for m in setup["seed_models"].values())) * len(scenarios)
    bar = tqdm(total=n_runs, desc="gull evaluate", unit="run", disable=not progress)
    uses_torch = any(name not in HAND_POLICIES for name in resolved)
    (out / "episodes").mkdir()
    env_id = scenarios[0].env_id
    with torch_threads() if uses_torch else contextlib.nullcontext():
        for name, pol in resolved.items():
            results[name], intervals[name] = {}, {}
            for sc in scenarios:
                run = _run(pol, sc, episodes, TRACED_EPISODES)
                runs[(name, sc.name)] = run
                results[name][sc.name] = summarise(run)
                if isinstance(pol, MPCRunner):
                    results[name][sc.name]["mpc"] = {"options": pol.record(), "compute": timing_summary(run)}
                intervals[name][sc.name] = _protocol_metrics(out, name, sc, run, setup, boot, warnings_)
                bar.update()
        setup["references"] = {
            sc.name: reference_record(
                MPC_REFERENCE, sc, eval_report.episode_rows(runs[(MPC_REFERENCE, sc.name)], False)
            )
            for sc in scenarios
            if (MPC_REFERENCE, sc.name) in runs
        }
        for (name, s), run in runs.items():
            ref = setup["references"].get(s)
            if ref is not None and name != MPC_REFERENCE:
                intervals[name][s]["vs_mpc"] = compare_with_oracle(
                    ref, eval_report.episode_rows(run, False), **boot
                )[0]
        seeds = _seeds(setup, runs, scenarios, episodes, boot, bar)
    bar.close()
    first = next(iter(resolved), None)
    oracle_rows = {
        s: oracle_row(rec, len(runs[(first, s)]["seeds"]), runs[(first, s)]["seeds"], **boot)
        for s, rec in oracles.items()
        if first is not None
    }
    strategies = {
        name: strategy(runs[(name, "nominal")]["traces"][0]) for name in resolved if (name, "nominal") in runs
    }
    merged = {
        name: {s: {**results[name][s], **intervals[name][s]} for s in results[name]} for name in results
    }
    record = {"env_id": env_id, "scenarios": {sc.name: sc.record() for sc in scenarios}, **merged}
    gap = {sc.name: gap_rows(sc.name, merged, oracle_rows.get(sc.name), seeds) for sc in scenarios}
    gap = {k: v for k, v in gap.items() if v is not None}
    extra = {"oracle": oracle_rows, "seeds": seeds, "gap": gap, "warnings": warnings_}
    record.update({k: v for k, v in extra.items() if v})  # only when there is something to report
    (out / "evaluation.json").write_text(dumps_json(record, source="evaluation.json"), encoding="utf-8")
    (out / "strategies.json").write_text(dumps_json(strategies, source="strategies.json"), encoding="utf-8")
    table = markdown_table(
        results, strategies, env_id=env_id, outcomes=table_outcomes(env_id), scenarios=scenarios
    )
    table += eval_report.protocol_sections(merged, boot, oracle=oracle_rows, seeds=seeds, warnings=warnings_)
    (out / "evaluation.md").write_text(table, encoding="utf-8")
    if figures:
        _figures(out, runs, list(resolved), scenarios, oracles.get("nominal"))
        if gap:
            gap_figure_of(out)
    return {"results": results, "intervals": intervals, "strategies": strategies, **extra}


def _protocol_metrics(out: Path, name: str, sc, run: dict, setup: dict, boot: dict, warnings_: list) -> dict:
    """The run's intervals and, with an oracle, its regret; writes episodes/NAME.SCENARIO.json."""
    metrics = eval_report.interval_metrics(run, **boot)
    rows = eval_report.episode_rows(run)
    rec = setup["oracles"].get(sc.name)
    if rec is not None:
        vs, regret = compare_with_oracle(rec, rows, **boot)
        metrics["vs_oracle"] = vs
        eval_report.add_regret(rows, regret)
        if vs["policy_success_oracle_none"]:
            warnings_.append(search_warning(setup["out"], name, sc.name, vs))
    text = eval_report.episodes_json(sc.env_id, name, sc.name, run, rows)
    (out / "episodes" / f"{name}.{sc.name}.json").write_text(text, encoding="utf-8")
    run["alpha_programs"] = run["alpha_programs"][:TRACED_EPISODES]  # the figures need no more
    return metrics


def _seeds(setup: dict, runs: dict, scenarios, episodes, boot: dict, bar) -> dict:
    """evaluation.json's ``seeds`` (:func:`agents.evaluate.seeds.evaluate_seeds`)."""
    oracles = setup["oracles"]

    def metrics(run):
        bar.update()
        return summarise(run)

    def compare(name, run):
        rows = eval_report.episode_rows(run, programs=False)
        vs = compare_with_oracle(oracles[name], rows, **boot)[0] if name in oracles else {}
        ref = setup.get("references", {}).get(name)
        if ref is not None:
            vs_mpc = compare_with_oracle(ref, rows, **boot)[0]
            vs["speed_regret_vs_mpc_median_mps"] = vs_mpc["speed_regret_median_mps"]
            vs["success_minus_mpc"] = vs_mpc["policy_success_common"] - vs_mpc["oracle_success_common"]
        return vs or None

    return evaluate_seeds(
        setup["seed_models"],
        setup["mains"],
        scenarios,
        boot,
        run=lambda pol, sc: _run(pol, sc, episodes, False),
        metrics=metrics,
        compare=compare,
        done=runs,
    )


def _figures(out: Path, runs: dict, names: list, scenarios, nominal_oracle) -> None:
    from . import figures as eval_figures

    env_id = scenarios[0].env_id
    flight = reference_flight_for(env_id)
    if not runs:
        return
    dt = next(iter(runs.values()))["config"].frame_dt_s
    oracle = nominal_program(nominal_oracle, dt)
    eval_figures.alpha_figure(out / "alpha_traces.png", runs, names, flight, oracle=oracle)
    eval_figures.trajectory_figure(out / "trajectories.png", runs, names, flight)
    eval_figures.distribution_figure(out / "distributions.png", runs, names, [sc.name for sc in scenarios])


def gap_figure_of(out) -> Path:
    """``out``/gap.png from ``out``/evaluation.json's ``gap`` and the regrets in its episode files
    (``gull evaluate`` calls it; so can anyone with an evaluation directory)."""
    from gull_env.core.files import load_json

    from . import figures as eval_figures

    out = Path(out)
    gap = load_json(out / "evaluation.json", limit_bytes=64 * 1024 * 1024)["gap"]
    regrets = {}
    for s, entry in gap.items():
        regrets[s] = {}
        for row in entry["rows"]:
            f = out / "episodes" / f"{row['row']}.{s}.json"
            if f.is_file():
                eps = load_json(f, limit_bytes=256 * 1024 * 1024)["episodes"]
                regrets[s][row["row"]] = [
                    e["speed_regret_mps"] for e in eps if e.get("speed_regret_mps") is not None
                ]
    eval_figures.gap_figure(out / "gap.png", gap, regrets)
    return out / "gap.png"


def table_outcomes(env_id: str) -> tuple[str, ...]:
    """The outcome columns of evaluation.md for ``env_id``: v0's frozen three, else every reported one."""
    cfg = vector_env_class(env_id).config_class  # its version and outcomes are class attributes
    return V0_TABLE_OUTCOMES if cfg.version == 0 else reported_outcomes(cfg)
