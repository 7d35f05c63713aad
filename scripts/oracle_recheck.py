"""Search an oracle.json's failures again with the thorough settings: is the first search complete there?

Usage: python scripts/oracle_recheck.py --oracle docs/data/oracle-v1/randomized/oracle.json \
    --scenario randomized [--env-id GullLanding-v1] [--scenario-file F.yml] [--first N] [--workers 2] \
    [--out recheck.json [--force]]

Each episode the file found nothing for is solved again with `gull oracle --thorough`'s settings
(gull_env.control.oracle.THOROUGH_OPTIONS), warm-started from its failing program
(gull_env.control.oracle_run.recheck_failures). Prints how many now succeed, and each episode whose
outcome or miss improved. A success found here means the first search was incomplete; none found
means only that this search found nothing either (best found, not a proof).
"""

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.scenarios import oracle_scenario  # noqa: E402
from gull_env.control.oracle import THOROUGH_OPTIONS  # noqa: E402
from gull_env.control.oracle_run import recheck_failures  # noqa: E402
from gull_env.core.outputs import check_file_targets, write_json  # noqa: E402

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--oracle", required=True, help="an oracle.json of gull oracle --scenario or --scenario-file")
p.add_argument("--scenario", help="the built-in scenario it was run on")
p.add_argument("--scenario-file", help="or the scenario file it was run on")
p.add_argument("--env-id", default="GullLanding-v1")
p.add_argument("--first", type=int, default=None, help="only the failures among the file's first N episodes")
p.add_argument("--workers", type=int, default=None, help="processes (default: every core)")
p.add_argument("--out", default=None, help="write every failure's rows, before and after, as JSON")
p.add_argument("--force", action="store_true")
a = p.parse_args()
if (a.scenario is None) == (a.scenario_file is None):
    p.error("give one of --scenario and --scenario-file")
if a.out:
    check_file_targets([a.out], a.force)
oracle = json.loads(Path(a.oracle).read_text(encoding="utf-8"))
if a.first is not None:
    if a.first < 1:
        p.error(f"--first must be a positive integer, got {a.first}")
    oracle["episodes"] = oracle["episodes"][: a.first]
sc = oracle_scenario(a.scenario_file or a.scenario, a.env_id, a.scenario_file is not None)
t0 = time.perf_counter()
rows = recheck_failures(oracle, sc, THOROUGH_OPTIONS, a.workers)
found = [r for r in rows if r["after"]["success"]]
took = time.perf_counter() - t0
print(f"{a.oracle}: {len(rows)} failures searched again in {took:.0f} s; {len(found)} now succeed")
for r in rows:
    b, n = r["before"], r["after"]
    if n["success"] or n["miss_m"] < b["miss_m"] - 1e-4:
        print(
            f"  seed {r['seed']}: {b['outcome']} {b['miss_m']:.4f} m -> {n['outcome']} {n['miss_m']:.4f} m, "
            f"{n['touchdown_speed_mps']:.3f} m/s, success {n['success']}"
        )
if a.out:
    write_json(a.out, {"oracle": a.oracle, "options": "THOROUGH_OPTIONS", "episodes": rows}, force=a.force)
