"""Milliseconds per SAC gradient step by PyTorch thread count, against the default (same run).

Usage: python scripts/bench_sac_threads.py [--threads 1 2] [--repeats 5] [--gradient-steps 500]
           [--json out.json]
"""

import argparse
import json

from benchlib_agents import sac_update_ms

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
p.add_argument("--repeats", type=int, default=5)
p.add_argument("--gradient-steps", type=int, default=500)
p.add_argument("--json", default=None)
a = p.parse_args()
r = sac_update_ms(a.threads, repeats=a.repeats, gradient_steps=a.gradient_steps)
for c, ms in r["ms_per_step"].items():
    ratio = r["ratio_to_default"][c]
    rel = "" if ratio is None else f", {ratio:.2f} x the default ({r['default_threads']} threads)"
    print(f"{c} thread(s): {ms:.2f} ms per SAC gradient step (median of {a.repeats}){rel}")
if a.json:
    with open(a.json, "w") as fh:
        json.dump(r, fh, indent=2, default=str)
