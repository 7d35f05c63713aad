"""The gap to the Oracle (foresight, best found), split into foresight, model knowledge and learning.

On one scenario's episodes (the same seeds for every row), with the MPC of the true model
(:data:`agents.evaluate.mpc_runs.MPC_REFERENCE`) as the causal reference:

- foresight = oracle - MPC (true model): what knowing the wind ahead buys a planner;
- model knowledge, per model error = MPC (true model) - MPC (that error): what knowing the model buys;
- learning, per agent (seed 0, and the five-seed IQM) = MPC (true model) - agent: what a causal
  controller with the true model achieves and the agent does not (negative: the agent does better).

Each share is given in success points (percentage points of the episodes) and, where both rows
succeed, as the median touchdown-speed regret. Successes carry Wilson intervals, medians
bootstrap intervals, IQMs stratified bootstrap intervals over seeds (:mod:`agents.evaluate.stats`).
"""

from __future__ import annotations

from .mpc_runs import MPC_REFERENCE, MPC_VARIANTS
from .oracle_compare import OracleRecord

__all__ = ["reference_record", "gap_rows", "GAP_AGENTS"]

#: the agents whose rows the decomposition shows
GAP_AGENTS = ("ppo", "sac")


def reference_record(name: str, sc, rows: list) -> OracleRecord:
    """A policy's episodes (:func:`agents.evaluate.report.episode_rows`) as the reference of
    :func:`agents.evaluate.oracle_compare.compare_with_oracle` (regret against that policy)."""
    nominal = rows and rows[0]["seed"] is None
    return OracleRecord(
        path=f"policy {name}",
        env_id=sc.env_id,
        scenario=sc.name,
        objective="min_speed",
        first_seed=None if nominal else sc.seed,
        episodes=tuple(rows),
    )


def _policy_row(name: str, kind: str, m: dict) -> dict:
    vs_o, vs_m = m.get("vs_oracle") or {}, m.get("vs_mpc") or {}
    return {
        "row": name,
        "kind": kind,
        "n_episodes": m["n_episodes"],
        "success_rate": m["success_rate"],
        "success_ci95": m["success_ci95"],
        "regret_vs_oracle_median_mps": vs_o.get("speed_regret_median_mps"),
        "regret_vs_oracle_ci95_mps": vs_o.get("speed_regret_median_ci95_mps"),
        "n_both_success_oracle": vs_o.get("n_both_success"),
        "regret_vs_mpc_median_mps": vs_m.get("speed_regret_median_mps"),
        "regret_vs_mpc_ci95_mps": vs_m.get("speed_regret_median_ci95_mps"),
        "n_both_success_mpc": vs_m.get("n_both_success"),
    }


def _iqm_row(name: str, iqm: dict) -> dict | None:
    if "success_rate" not in iqm:
        return None

    def get(key, part="iqm"):
        return iqm[key][part] if key in iqm else None

    return {
        "row": f"{name} (IQM)",
        "kind": "learned, IQM of seeds",
        "n_seeds": iqm["success_rate"]["n_seeds"],
        "success_rate": get("success_rate"),
        "success_ci95": get("success_rate", "ci95"),
        "regret_vs_oracle_median_mps": get("speed_regret_median_mps"),
        "regret_vs_oracle_ci95_mps": get("speed_regret_median_mps", "ci95"),
        "regret_vs_mpc_median_mps": get("speed_regret_vs_mpc_median_mps"),
        "regret_vs_mpc_ci95_mps": get("speed_regret_vs_mpc_median_mps", "ci95"),
    }


def gap_rows(scenario: str, merged: dict, oracle: dict | None, seeds: dict) -> dict | None:
    """evaluation.json's ``gap`` entry of one scenario, or None without an oracle and the reference MPC.

    ``merged``: {policy: {scenario: metrics with vs_oracle and vs_mpc}}; ``oracle``: the scenario's
    oracle row; ``seeds``: evaluation.json's ``seeds``.
    """
    if oracle is None or scenario not in merged.get(MPC_REFERENCE, {}):
        return None
    rows = [
        {
            "row": "oracle",
            "kind": "foresight (best found)",
            "n_episodes": oracle["n_episodes"],
            "success_rate": oracle["success_rate"],
            "success_ci95": oracle["success_ci95"],
            "regret_vs_oracle_median_mps": 0.0,
        }
    ]
    for name in MPC_VARIANTS:
        if scenario in merged.get(name, {}):
            kind = "causal, true model" if name == MPC_REFERENCE else "causal, model error"
            rows.append(_policy_row(name, kind, merged[name][scenario]))
    for name in GAP_AGENTS:
        if scenario in merged.get(name, {}):
            rows.append(_policy_row(name, "learned, seed of the policy row", merged[name][scenario]))
        iqm = seeds.get(name, {}).get("iqm", {}).get(scenario)
        if iqm:
            row = _iqm_row(name, iqm)
            if row is not None:
                rows.append(row)
    by = {r["row"]: r for r in rows}
    ref = by[MPC_REFERENCE]

    def points(a: dict, b: dict) -> float:
        return 100.0 * (a["success_rate"] - b["success_rate"])

    shares = {"foresight_points": points(by["oracle"], ref)}
    shares["foresight_regret_median_mps"] = ref["regret_vs_oracle_median_mps"]
    for name in MPC_VARIANTS:
        if name != MPC_REFERENCE and name in by:
            shares[f"model_points[{name}]"] = points(ref, by[name])
    for r in rows:
        if r["kind"].startswith("learned"):
            shares[f"learning_points[{r['row']}]"] = points(ref, r)
            shares[f"learning_regret_median_mps[{r['row']}]"] = r["regret_vs_mpc_median_mps"]
    return {
        "reference": MPC_REFERENCE,
        "rows": rows,
        "shares": shares,
        "definitions": {
            "foresight_points": "oracle success - MPC (true model) success, percentage points",
            "model_points[V]": "MPC (true model) - MPC variant V, percentage points",
            "learning_points[A]": "MPC (true model) - agent A, points (negative: the agent does better)",
            "regret": "median touchdown-speed difference on the episodes where both succeed [m/s]",
        },
    }
