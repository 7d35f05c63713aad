"""The oracle's compiled NLPs (gull_env.control.oracle_chain) against its inline ones, in the same run.

Usage: python scripts/bench_oracle_nlp.py [--env-id GullLanding-v0] [--scenario windy] [--episodes 12]
           [--rounds 3] [--json FILE]

Each round solves the scenario's first --episodes episodes (min speed, default search) twice, each
time in a fresh process on one core, once with ``OracleOptions(compiled=True)`` and once with
``compiled=False`` (which side goes first alternates by round). NLP builds are included, as in
bench_oracle.py's one-core figure. Prints the CPU per episode of each side, their ratio per round
and its median, and how the answers compare: the episodes only one side succeeds on, and the
largest touchdown-speed difference where both succeed. The load average is printed before and
after each process: the cores may be shared.
"""

import argparse
import dataclasses
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def solve_in_this_process(env_id: str, scenario: str, episodes: int, compiled: bool) -> list:
    sys.path.insert(0, str(ROOT))
    from agents.scenarios import oracle_scenario
    from gull_env.control.oracle import DEFAULT_OPTIONS, solve_episode
    from gull_env.control.oracle_run import episode_specs

    opts = dataclasses.replace(DEFAULT_OPTIONS, compiled=compiled)
    rows = []
    for spec in episode_specs(oracle_scenario(scenario, env_id, False), episodes):
        c = time.process_time()
        r = solve_episode(spec, "min_speed", opts=opts)
        rows.append(
            {
                "seed": r["seed"],
                "success": r["success"],
                "speed_mps": r["touchdown_speed_mps"],
                "cpu_s": time.process_time() - c,
            }
        )
    return rows


def load() -> str:
    return f"load {os.getloadavg()[0]:.2f}"


def side(a, compiled: bool) -> list:
    cmd = [
        sys.executable,
        __file__,
        "--worker",
        "compiled" if compiled else "inline",
        "--env-id",
        a.env_id,
        "--scenario",
        a.scenario,
        "--episodes",
        str(a.episodes),
    ]
    before = load()
    out = subprocess.run(
        cmd, check=True, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"}
    )
    rows = json.loads(out.stdout.strip().splitlines()[-1])
    cpu = sum(r["cpu_s"] for r in rows) / len(rows)
    print(
        f"  {'compiled' if compiled else 'inline  '}: {cpu:.2f} s CPU per episode ({before}, after {load()})",
        flush=True,
    )
    return rows


def compare(x: list, y: list) -> str:
    only = [a["seed"] for a, b in zip(x, y, strict=True) if a["success"] != b["success"]]
    both = [
        abs(a["speed_mps"] - b["speed_mps"])
        for a, b in zip(x, y, strict=True)
        if a["success"] and b["success"]
    ]
    worse = sum(
        a["speed_mps"] > b["speed_mps"] + 1e-6
        for a, b in zip(x, y, strict=True)
        if a["success"] and b["success"]
    )
    return (
        f"successes {sum(r['success'] for r in x)} (compiled) / {sum(r['success'] for r in y)} (inline); "
        f"only one side succeeds: {only or 'none'}; where both do, the largest speed difference is "
        f"{max(both, default=0.0):.2e} m/s, compiled slower touchdown by > 1e-6 m/s in {worse}"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env-id", default="GullLanding-v0")
    p.add_argument("--scenario", default="windy")
    p.add_argument("--episodes", type=int, default=12)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--json", default=None, help="write every round's rows here")
    p.add_argument("--worker", choices=["compiled", "inline"], help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.worker:
        print(json.dumps(solve_in_this_process(a.env_id, a.scenario, a.episodes, a.worker == "compiled")))
        return
    print(f"## {a.env_id} {a.scenario}, episodes 0-{a.episodes - 1}, min speed, one core per process")
    ratios, rounds = [], []
    for k in range(a.rounds):
        print(f"round {k + 1}:")
        first = k % 2 == 0
        got = {first: side(a, first)}
        got[not first] = side(a, not first)
        cc, vm = (sum(r["cpu_s"] for r in got[c]) for c in (True, False))
        ratios.append(cc / vm)
        rounds.append({"compiled": got[True], "inline": got[False]})
        print(f"  compiled / inline CPU: {cc / vm:.2f}; {compare(got[True], got[False])}", flush=True)
    print(
        f"median compiled / inline CPU over {a.rounds} rounds: {statistics.median(ratios):.2f} "
        f"(rounds {', '.join(f'{r:.2f}' for r in ratios)})"
    )
    if a.json:
        Path(a.json).write_text(json.dumps({"ratios": ratios, "rounds": rounds}, indent=1), encoding="utf-8")


if __name__ == "__main__":
    main()
