"""Merge `gull evaluate` episode files (or oracle.json files) into one `gull oracle --warm-start-from` file.

Usage: python scripts/merge_warm_starts.py EVAL/episodes/ppo.windy.json EVAL/episodes/sac.windy.json \
    --out warm_windy.json [--force]
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.strategy import merge_warm_starts  # noqa: E402
from gull_env.core.outputs import check_file_targets, write_json  # noqa: E402

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("files", nargs="+")
p.add_argument("--out", required=True)
p.add_argument("--force", action="store_true")
a = p.parse_args()
check_file_targets([a.out], a.force)
merged = merge_warm_starts(a.files)
write_json(a.out, merged, force=a.force)
print(f"wrote {a.out}: {len(merged['episodes'])} programs from {len(a.files)} files")
