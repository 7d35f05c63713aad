"""What a narrower perch zone costs the Oracle (foresight, best found), and where the policies stand.

Usage (docs/agents-v1.md, "What limits the regret and the miss"):
    gull oracle --env-id GullLanding-v1 --scenario-file docs/ablations/oracle_v1_randomized_r003.yml \
        --out DIR/r0.03
    python scripts/oracle_accuracy_cost.py --reference docs/data/oracle-v1/randomized/oracle.json \
        --narrowed DIR/r0.03/oracle.json --radius 0.03 \
        --policy ppo=results/evaluate-v1/episodes/ppo.randomized.json [--json out.json]

The narrowed oracle is the same scenario's episodes (seeds) in an env with ``perch_radius_m`` =
--radius. Printed: the median speed the narrower perch costs the oracle where both perch, the
episodes it loses, and per policy its share of perches within the radius and its regret against
the narrowed oracle (agents.oracle_compare.accuracy_cost).
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.oracle_compare import accuracy_cost, load_oracle  # noqa: E402
from gull_env.core.outputs import check_file_targets, write_json  # noqa: E402


def _policy(arg: str):
    name, sep, path = arg.partition("=")
    if not sep or not name or not path:
        raise SystemExit(f"--policy {arg!r}: give NAME=FILE (a gull evaluate episodes/*.json)")
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise SystemExit(f"--policy {path}: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("episodes"), list):
        raise SystemExit(f"--policy {path}: not a gull evaluate episodes file (no 'episodes' list)")
    return name, data["episodes"]


def _ci(v):
    return "–" if v is None else f"[{v[0]:.3f}, {v[1]:.3f}]"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reference", required=True, help="oracle.json of the scenario")
    p.add_argument(
        "--narrowed", required=True, help="oracle.json of its episodes with perch_radius_m = --radius"
    )
    p.add_argument("--radius", type=float, required=True, help="the narrowed perch_radius_m [m]")
    p.add_argument("--policy", action="append", default=[], help="NAME=episodes file; repeatable")
    p.add_argument("--json", help="write the summary here")
    p.add_argument("--force", action="store_true", help="overwrite --json")
    a = p.parse_args(argv)
    if a.json:
        check_file_targets([a.json], a.force)
    try:
        out = accuracy_cost(
            load_oracle(a.reference), load_oracle(a.narrowed), a.radius, dict(_policy(x) for x in a.policy)
        )
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    o = out["oracle"]
    print(
        f"Oracle (foresight, best found), perch within {a.radius} m against the reference "
        f"({o['n_common']} common episodes):"
    )
    print(
        f"  perched: reference {o['oracle_success_common']:.1%}, narrowed {o['policy_success_common']:.1%}; "
        f"lost {len(o['lost_seeds'])} {o['lost_seeds']}, gained {o['policy_success_oracle_none']}"
    )
    print(
        f"  speed cost where both perch (n = {o['n_both_success']}): median "
        f"{o['speed_regret_median_mps']:.4f} m/s {_ci(o['speed_regret_median_ci95_mps'])}, "
        f"p95 {o['speed_regret_p95_mps']:.4f} m/s"
    )
    for name, vs in out["policies"].items():
        med = vs["speed_regret_median_mps"]
        print(
            f"  {name}: perched within {a.radius} m on {vs['success_within_radius']:.1%} of "
            f"{vs['n_common']} common episodes; regret against the narrowed oracle "
            f"(n = {vs['n_both_success']}): median "
            + ("–" if med is None else f"{med:.3f} m/s {_ci(vs['speed_regret_median_ci95_mps'])}")
        )
    if a.json:
        write_json(a.json, out, force=a.force)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
