"""Full-sweep speed against scipy's solve_ivp, RK4 accuracy and `gull reproduce` wall time.

Usage: python scripts/bench_sweep.py [--repeats 7] [--ivp-every 1] [--busy] [--peer-rev REV [--peer-rounds 5]]
                                    [--json out.json [--force]]

``--peer-rev 9011c58`` also times the sweep of that revision (the kernel behind issue 14's 0.10 s)
in alternation with this tree, in fresh processes on the same flight, and prints the ratio
(scripts/benchlib_peer.py): a figure that carries across machines, where seconds do not.
"""

import argparse
import contextlib
from pathlib import Path

from benchlib import bench_sweep
from benchlib_load import busy_cores, check_json_out, write_json_out
from benchlib_peer import peer_sweep

from gull_env.core.flight import REFERENCE_FLIGHT_V1_PATH

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--repeats", type=int, default=7)
p.add_argument(
    "--ivp-every", type=int, default=1, help="time solve_ivp on every n-th grid point and scale up"
)
p.add_argument("--json", default=None)
p.add_argument("--busy", action="store_true", help="run with every core but one in a busy loop")
p.add_argument("--force", action="store_true", help="replace an existing --json file")
p.add_argument("--peer-rev", default=None, help="also time this git revision's sweep, interleaved (9011c58)")
p.add_argument("--peer-rounds", type=int, default=5, help="alternating rounds with --peer-rev")
a = p.parse_args()
check_json_out(a.json, a.force)
with busy_cores() if a.busy else contextlib.nullcontext():
    r = bench_sweep(repeats=a.repeats, ivp_every=a.ivp_every)
    if a.peer_rev:
        repo = Path(__file__).resolve().parent.parent
        r["peer"] = peer_sweep(a.peer_rev, repo, REFERENCE_FLIGHT_V1_PATH, a.peer_rounds, a.repeats)
print(
    f"full sweep (1681 trajectories x 10000 RK4 steps): median {r['sweep_median_s']:.3f} s over "
    f"{a.repeats} runs"
)
print(f"solve_ivp per trajectory ({r['solve_ivp']}): {r['solve_ivp_full_grid_s']:.1f} s for the grid")
print(f"ratio solve_ivp / ours: {r['speedup_vs_solve_ivp']:.0f}x")
print(f"RK4 vs DOP853 (rtol 1e-10) at (2.25, 1.25), end point: {r['best_fit_end_error_vs_dop853_m']:.2e} m")
print(f"gull reproduce wall time (fresh process, figures included): median {r['reproduce_median_s']:.2f} s")
if a.peer_rev:
    q = r["peer"]
    peer_s, ours_s = (", ".join(f"{t:.3f}" for t in q[k]) for k in ("peer_median_s", "ours_median_s"))
    print(
        f"against {q['peer_rev']}, {q['rounds']} alternating rounds of {q['repeats']} sweeps each "
        f"(fresh processes): peer medians {peer_s} s; ours {ours_s} s"
    )
    each = ", ".join(f"{x:.2f}" for x in q["ratio_ours_to_peer"])
    print(f"ratio ours / {q['peer_rev']}: median {q['ratio_median']:.2f} ({each})")
if a.json:
    write_json_out(a.json, r, a.force)
