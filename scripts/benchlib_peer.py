"""The sweep against an earlier revision's sweep, interleaved in one run (``bench_sweep.py --peer-rev``).

An absolute target such as "the sweep in <= 0.06 s" was set on one machine; on another CPU the
same code runs at another speed. So the peer here is a named revision of this project (for issue
14, 9011c58: the kernel that took the issue's 0.10 s), copied with ``git archive`` and timed in
alternation with the working tree, each round in fresh processes, on the same flight file. The
ratio of the two medians in each round is what carries from machine to machine.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from benchlib_cold import _copy

__all__ = ["peer_sweep", "SNIPPET"]

#: time ``repeats`` sweeps of the paper grid on one flight file, after one untimed call (the compile);
#: only names that every revision since 9011c58 exports (gull_env.sweep, load_flight, TABLE1_V0_MPS)
SNIPPET = (
    "import json, statistics, sys, time\n"
    "import gull_env\n"
    "fl = gull_env.load_flight(sys.argv[1])\n"
    "gull_env.sweep(fl, v0=gull_env.TABLE1_V0_MPS)\n"
    "ts = []\n"
    "for _ in range(int(sys.argv[2])):\n"
    "    t0 = time.perf_counter(); r = gull_env.sweep(fl, v0=gull_env.TABLE1_V0_MPS)\n"
    "    ts.append(time.perf_counter() - t0)\n"
    "print(json.dumps({'median_s': statistics.median(ts), 'best_fit': list(r.best_fit)}))\n"
)


def _time(root: Path, flight: Path, repeats: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run(
        [sys.executable, "-c", SNIPPET, str(flight), str(repeats)],
        cwd=root,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def peer_sweep(rev: str, repo: str | Path, flight: str | Path, rounds: int = 5, repeats: int = 9) -> dict:
    """Per round: the median of ``repeats`` sweeps by revision ``rev``, then by the working tree ``repo``.

    Each side runs in its own process, from its own copy (the peer's compiled cache lives in its
    temporary copy). Returns both sides' medians per round, each round's ratio (ours / peer) and
    the median ratio; the two best fits must agree.
    """
    repo, flight = Path(repo).resolve(), Path(flight).resolve()
    peer, ours = [], []
    with tempfile.TemporaryDirectory() as d:
        root = _copy(rev, repo, Path(d), ("gull_env",))  # older revisions have no agents/
        for _ in range(rounds):
            peer.append(_time(root, flight, repeats))
            ours.append(_time(repo, flight, repeats))
    pairs = list(zip(peer, ours, strict=True))
    if any(p["best_fit"] != o["best_fit"] for p, o in pairs):
        fits = f"{rev} {peer[0]['best_fit']}, working tree {ours[0]['best_fit']}"
        raise RuntimeError(f"the best fits differ: {fits}")
    ratios = [o["median_s"] / p["median_s"] for p, o in pairs]
    return {
        "peer_rev": rev,
        "flight": str(flight),
        "rounds": rounds,
        "repeats": repeats,
        "peer_median_s": [p["median_s"] for p in peer],
        "ours_median_s": [o["median_s"] for o in ours],
        "ratio_ours_to_peer": ratios,
        "ratio_median": statistics.median(ratios),
        "best_fit": ours[0]["best_fit"],
    }
