"""Success by the episode's steady wind (or start), from `gull evaluate` episode files and oracle.json files.

Usage:
    python scripts/wind_breakdown.py --scenario windy --env-id GullLanding-v1 \
        --file results/evaluate-v1/episodes/ppo.windy.json --file results/oracle-v1/windy/oracle.json \
        [--by wind|start_speed|start_height] [--edges=-1.5,-1,-0.5,0,0.5,1,1.5] [--json out.json]

Each file's episodes are binned by what its env drew at the seeded reset (agents.breakdown): the
steady along-track wind (positive: tailwind; the default), the start's ground speed, or its height
above the buoy top.
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.breakdown import MEASURES, success_by  # noqa: E402
from agents.scenarios import load_scenario_file, resolve_scenario  # noqa: E402
from gull_env.core.outputs import check_file_targets, write_json  # noqa: E402

DEFAULT_EDGES = {
    "wind": "-1.5,-1,-0.5,0,0.5,1,1.5",
    "start_speed": "4.7,4.9,5.1,5.3,5.5,5.7,5.9,6.1",
    "start_height": "0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0",
}
TITLE = {
    "wind": "steady wind w_x' [m/s] (positive: tailwind)",
    "start_speed": "the start's ground speed [m/s]",
    "start_height": "the start's height above the buoy top [m]",
}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", required=True, help="a built-in scenario name, or a scenario .yml file")
    p.add_argument("--env-id", default="GullLanding-v1")
    p.add_argument("--file", action="append", required=True, help="an episodes/*.json or oracle.json")
    p.add_argument("--by", choices=sorted(MEASURES), default="wind", help="what to bin the episodes by")
    p.add_argument(
        "--edges",
        default=None,
        help="bin edges [m/s or m]; default -1.5,...,1.5 (wind), 4.7,4.9,...,6.1 (start_speed), "
        "0.3,0.4,...,1.0 (start_height)",
    )
    p.add_argument("--json", default=None)
    p.add_argument("--force", action="store_true")
    a = p.parse_args(argv)
    if a.json:
        check_file_targets([a.json], a.force)
    source = load_scenario_file(a.scenario) if a.scenario.endswith((".yml", ".yaml")) else a.scenario
    sc = resolve_scenario(source, a.env_id)
    edges = [float(x) for x in (a.edges or DEFAULT_EDGES[a.by]).split(",")]
    unit = MEASURES[a.by]
    table = {}
    for f in a.file:
        head = json.loads(Path(f).read_text(encoding="utf-8"))
        name = head.get("policy") or f"oracle ({head.get('objective')})"
        table[name] = success_by(f, sc.kwargs(), edges, by=a.by)
    rows = next(iter(table.values()))
    bins = [f"{r[f'{a.by}_lo_{unit}']:+.2f}..{r[f'{a.by}_hi_{unit}']:+.2f}" for r in rows]
    print(f"success by {TITLE[a.by]}, scenario {sc.name}")
    print("| file | " + " | ".join(bins) + " |")
    print("| --- |" + " --- |" * len(bins))
    for name, rows in table.items():
        cells = [
            "–" if r["success_rate"] is None else f"{100 * r['success_rate']:.0f} % ({r['episodes']})"
            for r in rows
        ]
        print(f"| {name} | " + " | ".join(cells) + " |")
    if a.json:
        out = {"scenario": sc.name, "by": a.by, f"edges_{unit}": edges, "table": table}
        write_json(a.json, out, force=a.force)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
