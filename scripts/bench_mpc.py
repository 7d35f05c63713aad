"""The MPC's compute per control frame and per episode on one core, against the frame period and
against the oracle's solve of the same episodes.

Usage: python scripts/bench_mpc.py [--episodes 4] [--repeats 3] [--every 1,3,6] [--json FILE] [--force]

The episodes are held out from the evaluation's: the windy and randomized scenarios' env
keywords with first seeds 29000 and 19000 (``gull evaluate`` uses 20000 and 10000 on). The
process is pinned to one core (``os.sched_setaffinity``; other processes may share it: the CPU
time of this process, ``time.process_time``, is the figure, wall time is printed beside it). One
untimed episode first builds the NLPs and the nominal plan (once per process, as in a worker of
``gull evaluate``). Per setting: the CPU time of every act() over all frames / frames, the median
per episode, the median over ``--repeats`` runs; the peers: the frame period (1 / 60 s, real time)
and the oracle (``gull oracle``'s search, foresight) on the same episodes, timed in the same run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

from benchlib import check_json_out, write_json_out

HELD_OUT = {"windy": 29000, "randomized": 19000}


def _episodes(n: int):
    from gull_env.envs.scenarios import resolve_scenario

    return [
        (resolve_scenario(name, "GullLanding-v1"), seed + k)
        for name, seed in HELD_OUT.items()
        for k in range(n)
    ]


def mpc_run(episodes, every: int) -> dict:
    """CPU [s] per frame over all episodes, and per episode, of the MPC re-planning every ``every`` frames."""
    from agents.evaluate.episodes import run_episodes
    from gull_env.control.mpc import MPCOptions, MPCPolicy

    cpu, frames, per_episode, success = 0.0, 0, [], 0
    for sc, seed in episodes:
        policy = MPCPolicy(sc.kwargs(), MPCOptions(replan_every=every))
        run = run_episodes(policy, sc, 1, seed=seed, record=False)
        c = policy.controllers[0]
        cpu += sum(c.frame_cpu_s)
        frames += c.frame
        per_episode.append(sum(c.frame_cpu_s))
        success += bool(run["success"][0])
    return {
        "cpu_ms_per_frame": 1e3 * cpu / frames,
        "cpu_s_per_episode": statistics.median(per_episode),
        "success": success,
    }


def oracle_run(episodes) -> float:
    """Median CPU [s] of the oracle's solve per episode."""
    from gull_env.control.oracle import solve_episode
    from gull_env.control.oracle_episode import EpisodeSpec

    times = []
    for sc, seed in episodes:
        c0 = time.process_time()
        solve_episode(EpisodeSpec(sc.env_id, sc.kwargs(), seed, sc.options()))
        times.append(time.process_time() - c0)
    return statistics.median(times)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=4, help="per scenario (default: %(default)s)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--every", default="1,3,6", help="re-plan intervals to time [frames]")
    p.add_argument("--json", default=None)
    p.add_argument("--force", action="store_true")
    a = p.parse_args(argv)
    check_json_out(a.json, a.force)
    os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    everys = [int(x) for x in a.every.split(",")]
    eps = _episodes(a.episodes)
    mpc_run(eps[:1], everys[0])  # untimed: the NLPs and the nominal plan of this process
    frame_ms = 1e3 / 60.0
    runs: dict = {e: [] for e in everys}
    oracle = []
    for _ in range(a.repeats):
        for e in everys:
            runs[e].append(mpc_run(eps, e))
        oracle.append(oracle_run(eps))
    oracle_s = statistics.median(oracle)
    result = {
        "episodes": len(eps),
        "repeats": a.repeats,
        "oracle_cpu_s_per_episode": oracle_s,
        "settings": {},
    }
    print(f"{len(eps)} held-out episodes, {a.repeats} runs, one core; medians of the runs")
    print(f"oracle (foresight): {oracle_s:.2f} s CPU per episode")
    for e in everys:
        ms = statistics.median(r["cpu_ms_per_frame"] for r in runs[e])
        per_ep = statistics.median(r["cpu_s_per_episode"] for r in runs[e])
        succ = runs[e][0]["success"]
        result["settings"][str(e)] = {
            "cpu_ms_per_frame": ms,
            "cpu_s_per_episode": per_ep,
            "vs_frame_period": ms / frame_ms,
            "vs_oracle_per_episode": per_ep / oracle_s,
            "successes": succ,
        }
        print(
            f"mpc, re-plan every {e}: {ms:.1f} ms CPU per frame = {ms / frame_ms:.2f} x the frame period "
            f"(target <= 1), {per_ep:.2f} s per episode = {per_ep / oracle_s:.2f} x the oracle's solve; "
            f"{succ}/{len(eps)} perched"
        )
    if a.json:
        write_json_out(a.json, result, a.force)
    return 0


if __name__ == "__main__":
    sys.exit(main())
