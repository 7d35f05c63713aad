"""The 4-D sweep (41 x 41 x 9 x 9) in-process and on a LocalCluster of 1 and 2 workers; Dask's cost per chunk.

Usage: python scripts/bench_sweep_nd.py [--repeats 3] [--small] [--json out.json [--force]]

Throughputs are trajectories per second of the sweep itself (the cluster is started, and its workers
have loaded the kernel, before the clock starts; the start-up is reported apart), medians of
``--repeats`` runs, with the ratio to the in-process run measured in the same run. Dask's overhead per
chunk: a LocalCluster of 2 workers mapping 200 chunks that do nothing but return a chunk-sized result
(the shared data scattered as for the sweep), time x workers / chunks.
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import time

import numpy as np

GRID = ["cl_max=0:10:41", "cd_max=0:10:41", "headwind_mps=0:4:9", "gust_mps=0:2:9"]
SMALL = ["cl_max=0:10:21", "cd_max=0:10:21", "headwind_mps=0:4:3", "gust_mps=0:2:3"]
FIXED = ["gust_time_s=0.9", "gust_length_s=0.7"]


def _load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def _noop(chunk, shared):  # a chunk of the sweep's size that computes nothing
    return np.zeros((shared, 7)), 0.0


def chunk_overhead(client, points: int, n: int = 200) -> float:
    """Seconds of Dask's own work per chunk (submit, schedule, call, ship a result of ``points`` rows)."""
    from gull_env.scale.engine import map_chunks, n_workers

    map_chunks(_noop, range(20), client, shared=points, progress=False)  # warm
    t0 = time.perf_counter()
    map_chunks(_noop, range(n), client, shared=points, progress=False)
    return (time.perf_counter() - t0) * n_workers(client) / n


def _cluster(n: int):
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    )
    return cluster, Client(cluster)


def _timed(grid, scheduler=None):
    from gull_env.scale.sweep_nd import sweep_nd

    t0 = time.perf_counter()
    r = sweep_nd(grid, FIXED, scheduler=scheduler)
    return time.perf_counter() - t0, r


def _same(a, b) -> bool:
    same = all(np.array_equal(a.values[k], b.values[k], equal_nan=True) for k in a.values)
    return same and np.array_equal(a.pattern_code, b.pattern_code)


def run(grid, repeats: int) -> dict:
    """The three runs, interleaved repeat by repeat (a changing load then moves all three alike)."""
    from gull_env.core.threads import num_threads
    from gull_env.scale.sweep_nd import sweep_nd

    warm = ["cl_max=1,2", "headwind_mps=0,1"]
    sweep_nd(warm, FIXED)  # compile or load the kernel's cache
    out: dict = {"grid": grid, "fixed": FIXED, "repeats": repeats, "cores": os.cpu_count(),
                 "in_process_threads": num_threads(), "load_before": _load()}  # fmt: skip
    clients, rows = {}, {"in-process": {"times_s": []}}
    try:
        for workers in (1, 2):
            t0 = time.perf_counter()
            clients[workers] = _cluster(workers)
            sweep_nd(warm, FIXED, scheduler=clients[workers][1])  # the workers load the kernel
            rows[f"local:{workers}"] = {"times_s": [], "start_s": time.perf_counter() - t0}
        for _ in range(repeats):
            dt, ref = _timed(grid)
            rows["in-process"]["times_s"].append(dt)
            for workers, (_, client) in clients.items():
                dt, res = _timed(grid, client)
                assert _same(res, ref), "a distributed run differs from the in-process one"
                rows[f"local:{workers}"]["times_s"].append(dt)
                rows[f"local:{workers}"].update(
                    chunks=res.run["n_chunks"], chunk_points=res.run["chunk_points"]
                )
        rows["in-process"].update(chunks=ref.run["n_chunks"], chunk_points=ref.run["chunk_points"])
        out["chunk_overhead_s"] = chunk_overhead(clients[2][1], rows["local:2"]["chunk_points"])
    finally:
        for cluster, client in clients.values():
            client.close()
            cluster.close()
    n = int(np.prod(ref.shape))
    base = statistics.median(rows["in-process"]["times_s"])
    for row in rows.values():
        med = statistics.median(row["times_s"])
        row.update(median_s=med, trajectories_per_s=n / med, ratio_to_in_process=base / med)
    out.update(n_trajectories=n, runs=rows, identical_results=True, load_after=_load())
    return out


def main() -> None:
    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from benchlib_load import check_json_out, write_json_out

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--small", action="store_true", help="a 21 x 21 x 3 x 3 grid (a quick check)")
    p.add_argument("--json", default=None)
    p.add_argument("--force", action="store_true", help="replace an existing --json file")
    a = p.parse_args()
    check_json_out(a.json, a.force)
    r = run(SMALL if a.small else GRID, a.repeats)
    print(
        f"{r['n_trajectories']} trajectories; load average before {r['load_before']}, after {r['load_after']}"
    )
    print("| run | chunks x points | median s | trajectories/s | vs in-process | start-up s |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, row in r["runs"].items():
        print(
            f"| {name} | {row['chunks']} x {row['chunk_points']} | {row['median_s']:.2f} | "
            f"{row['trajectories_per_s']:.0f} | {row['ratio_to_in_process']:.2f} | "
            f"{row.get('start_s', 0):.1f} |"
        )
    print(f"Dask overhead per chunk (LocalCluster of 2): {1e3 * r['chunk_overhead_s']:.2f} ms")
    if a.json:
        write_json_out(a.json, r, a.force)


if __name__ == "__main__":  # the LocalCluster's worker processes import this file
    main()
