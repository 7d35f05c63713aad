"""Slowest touchdown on the buoy from the nominal start (open-loop alpha optimisation).

Usage: python scripts/min_touchdown_speed.py [--knots 8] [--maxiter 200]
"""

import argparse
import json

from gull_env.control.open_loop import min_touchdown_speed

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--knots", type=int, default=8)
p.add_argument("--maxiter", type=int, default=200)
a = p.parse_args()
r = min_touchdown_speed(n_knots=a.knots, maxiter=a.maxiter, safe_speed_mps=100.0)
print(json.dumps(r, indent=2))
