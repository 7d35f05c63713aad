"""Targets of `gull oracle` (Oracle: foresight, best found): nominal minimum speed, solve time, scenarios.

Usage: python scripts/bench_oracle.py [--episodes 100] [--workers 2] [--one-core 10] [--feasibility DIR]
           [--scenarios randomized,windy] [--skip-nominal] [--out DIR [--force]]

Prints: (1) the slowest touchdown from the nominal start in still air, v0 and v1, for the default
and the thorough search, with the solve time on one core (wall and CPU, first in a fresh process
with its NLPs built, then again); (2) the solve time of the first --one-core randomized v0
episodes on one core (wall and CPU per episode, NLP builds included); (3) on the v0 scenarios,
the success rate and the wall time of --episodes episodes on --workers processes and, with
--feasibility DIR (SCENARIO.json of scripts/landing_feasibility.py), every episode the DE
programs landed that the oracle did not. The load average is printed before and after each
timed part: the cores may be shared. --out DIR keeps each scenario's oracle.json in DIR/SCENARIO/.
"""

import argparse
import json
import os
import time
from pathlib import Path

from gull_env.control.oracle import DEFAULT_OPTIONS, THOROUGH_OPTIONS, solve_episode
from gull_env.control.oracle_cli import read_scenario_yaml
from gull_env.control.oracle_episode import EpisodeSpec
from gull_env.control.oracle_run import episode_specs, run_oracle, write_oracle
from gull_env.core.outputs import check_dir_target

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "agents" / "scenarios" / "GullLanding-v0"

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--episodes", type=int, default=100)
p.add_argument("--workers", type=int, default=2)
p.add_argument("--one-core", type=int, default=10, help="randomized episodes timed on one core (0: none)")
p.add_argument("--feasibility", default=None, help="directory with SCENARIO.json of the DE search")
p.add_argument("--scenarios", default="randomized,windy", help="comma-separated v0 scenarios ('' for none)")
p.add_argument("--skip-nominal", action="store_true")
p.add_argument("--out", default=None, help="keep DIR/SCENARIO/oracle.json")
p.add_argument("--force", action="store_true", help="replace the oracle.json files under --out")
a = p.parse_args()
names = list(filter(None, a.scenarios.split(",")))
if a.out:  # refused before any work unless new, empty or --force
    for name in names:
        check_dir_target(Path(a.out) / name, a.force, where=f"--out {a.out}", names=["oracle.json"])


def load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def timed(spec, opts):
    t, c = time.perf_counter(), time.process_time()
    r = solve_episode(spec, "min_speed", opts=opts)
    return r, time.perf_counter() - t, time.process_time() - c


if not a.skip_nominal:
    print(f"## nominal start, still air, min touchdown speed (replayed in the env); {load()}")
    for env_id in ("GullLanding-v0", "GullLanding-v1"):
        spec = EpisodeSpec(env_id, {}, None, {"nominal": True})
        for name, opts in (("default", DEFAULT_OPTIONS), ("thorough", THOROUGH_OPTIONS)):
            _, wall0, cpu0 = timed(spec, opts)  # the first in this process builds its NLPs
            r, wall, cpu = timed(spec, opts)
            print(
                f"{env_id} {name:8s}: {r['touchdown_speed_mps']:.4f} m/s ({r['outcome']}, {r['method']}); "
                f"one core: {wall:.2f} s wall / {cpu:.2f} s CPU (NLPs built), "
                f"first {wall0:.2f} s / {cpu0:.2f} s",
                flush=True,
            )
    print("DE 8-knot programs (docs/agents.md): v0 4.25 m/s; free switching times 4.215; per-frame 4.183")

if a.one_core:
    sc = read_scenario_yaml(SCENARIOS / "randomized.yml")
    print(f"## one core, randomized v0 episodes 0..{a.one_core - 1} in one process; {load()}")
    walls, cpus = [], []
    for spec in episode_specs(sc, a.one_core):
        r, wall, cpu = timed(spec, DEFAULT_OPTIONS)
        walls.append(wall)
        cpus.append(cpu)
        print(f"  seed {spec.seed}: {r['touchdown_speed_mps']:.4f} m/s, {wall:.2f} s wall, {cpu:.2f} s CPU")
    n = len(cpus)
    print(
        f"mean per episode (NLP builds included): {sum(walls) / n:.2f} s wall, {sum(cpus) / n:.2f} s CPU; "
        f"max {max(cpus):.2f} s CPU; {load()}",
        flush=True,
    )

for name in names:
    sc = read_scenario_yaml(SCENARIOS / f"{name}.yml")
    before = load()
    t0 = time.perf_counter()
    r = run_oracle(sc, "min_speed", 0.0, a.episodes, DEFAULT_OPTIONS, None, a.workers, progress=False)
    wall = time.perf_counter() - t0
    if a.out:
        write_oracle(r, Path(a.out) / name, force=a.force)
    ok = {e["seed"] for e in r["episodes"] if e["success"]}
    n = len(r["episodes"])
    cpu = sum(e["solve_cpu_s"] for e in r["episodes"]) / n
    line = (
        f"{name}: oracle success {len(ok)}/{n}, {wall:.0f} s wall on {a.workers} processes "
        f"(mean {cpu:.2f} s CPU per episode); {before} -> {load()[13:]}"
    )
    if a.feasibility:
        de = json.loads((Path(a.feasibility) / f"{name}.json").read_text())["episodes"][: a.episodes]
        de_ok = {e["seed"] for e in de if e["success"]}
        line += f"; DE {len(de_ok)}/{len(de)}; DE-only successes {sorted(de_ok - ok)}"
        line += f"; oracle-only {len(ok - de_ok)}"
        speed = {e["seed"]: e["touchdown_speed_mps"] for e in r["episodes"]}
        faster = {e["seed"]: speed[e["seed"]] - e["speed_mps"] for e in de if e["seed"] in ok & de_ok}
        faster = {k: round(v, 4) for k, v in faster.items() if v > 0}
        both = len(ok & de_ok)
        line += f"; both land: oracle's touchdown faster than DE's in {len(faster)} of {both} {faster}"
    print(line, flush=True)
