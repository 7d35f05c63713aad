"""Best found open-loop landing per evaluation episode (differential evolution with foresight).

Usage: python scripts/landing_feasibility.py --scenario windy [--episodes 100]
           [--knots 8] [--span 2.0] [--popsize 20] [--maxiter 100] [--out F] [--force]
"""

import argparse

from agents.feasibility import open_loop_search, write_search
from gull_env.core.outputs import check_file_targets

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--scenario", default="windy")
p.add_argument("--episodes", type=int, default=100)
p.add_argument("--knots", type=int, default=8)
p.add_argument("--span", type=float, default=2.0, help="knots cover [0, SPAN] s of episode time")
p.add_argument("--popsize", type=int, default=20)
p.add_argument("--maxiter", type=int, default=100)
p.add_argument("--out", default=None, help="JSON file (default results/feasibility/SCENARIO.json)")
p.add_argument("--force", action="store_true")
a = p.parse_args()
out = a.out or f"results/feasibility/{a.scenario}.json"
try:
    check_file_targets([out], a.force)  # before the search, not after
    r = open_loop_search(
        a.scenario, a.episodes, n_knots=a.knots, span_s=a.span, popsize=a.popsize, maxiter=a.maxiter
    )
    path = write_search(r, out, a.force)
except (ValueError, OSError) as exc:
    raise SystemExit(f"error: {exc}") from None
print(
    f"{a.scenario}: a successful open-loop landing found in {r['success_rate']:.0%} of "
    f"{r['n_episodes']} episodes; "
    f"landed {r['landed_rate']:.0%}; median best speed {r['speed_median_mps']:.2f} m/s -> {path}"
)
