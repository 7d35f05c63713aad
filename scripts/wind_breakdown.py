"""Success by the episode's steady wind, from `gull evaluate` episode files and oracle.json files.

Usage:
    python scripts/wind_breakdown.py --scenario windy --env-id GullLanding-v1 \
        --file results/evaluate-v1/episodes/ppo.windy.json --file results/oracle-v1/windy/oracle.json \
        [--edges=-1.5,-1,-0.5,0,0.5,1,1.5] [--json out.json]

Each file's episodes are binned by the steady along-track wind its env drew (positive: tailwind).
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.breakdown import success_by_wind  # noqa: E402
from agents.scenarios import load_scenario_file, resolve_scenario  # noqa: E402
from gull_env.core.outputs import check_file_targets, write_json  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", required=True, help="a built-in scenario name, or a scenario .yml file")
    p.add_argument("--env-id", default="GullLanding-v1")
    p.add_argument("--file", action="append", required=True, help="an episodes/*.json or oracle.json")
    p.add_argument("--edges", default="-1.5,-1,-0.5,0,0.5,1,1.5", help="bin edges of the wind [m/s]")
    p.add_argument("--json", default=None)
    p.add_argument("--force", action="store_true")
    a = p.parse_args(argv)
    if a.json:
        check_file_targets([a.json], a.force)
    source = load_scenario_file(a.scenario) if a.scenario.endswith((".yml", ".yaml")) else a.scenario
    sc = resolve_scenario(source, a.env_id)
    edges = [float(x) for x in a.edges.split(",")]
    table = {}
    for f in a.file:
        head = json.loads(Path(f).read_text(encoding="utf-8"))
        name = head.get("policy") or f"oracle ({head.get('objective')})"
        table[name] = success_by_wind(f, sc.kwargs(), edges)
    bins = [f"{r['wind_lo_mps']:+.1f}..{r['wind_hi_mps']:+.1f}" for r in next(iter(table.values()))]
    print(f"success by steady wind w_x' [m/s] (positive: tailwind), scenario {sc.name}")
    print("| file | " + " | ".join(bins) + " |")
    print("| --- |" + " --- |" * len(bins))
    for name, rows in table.items():
        cells = [
            "–" if r["success_rate"] is None else f"{100 * r['success_rate']:.0f} % ({r['episodes']})"
            for r in rows
        ]
        print(f"| {name} | " + " | ".join(cells) + " |")
    if a.json:
        write_json(a.json, {"scenario": sc.name, "edges_mps": edges, "table": table}, force=a.force)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
