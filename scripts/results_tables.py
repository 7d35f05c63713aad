"""Render the result tables of README.md and docs/results.md from the committed result files.

Usage: python scripts/results_tables.py [--check]

Each table is the text between ``<!-- results:NAME -->`` and ``<!-- /results:NAME -->`` in a page,
made by one pure function from files under data/results/ (and agents/models/*.json for training
times). Without options the blocks are rewritten in place; ``--check`` changes nothing and exits 1,
naming every block that differs from what the files give (CI runs it). Standard library only.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "data" / "results"

# page -> the blocks it holds
PAGES = {
    "README.md": ("reproduce", "evaluate-v0", "evaluate-v1"),
    "docs/results.md": (
        "reproduce",
        "fit",
        "fit-summary",
        "evaluate-v0",
        "evaluate-v1",
        "evaluate-v1-goals",
        "gap",
        "gap-shares",
        "training",
    ),
}

V0_POLICIES = (
    ("seagull", "seagull replay"),
    ("glide", "glide (α = π/8)"),
    ("flare", "flare"),
    ("ppo", "PPO"),
    ("sac", "SAC"),
)
V1_POLICIES = (("flare", "flare"), ("ppo", "PPO"), ("sac", "SAC"))
BUILT_IN_V1 = ("nominal", "randomized", "windy", "gusty")
HELD_OUT = "v1_headwind_wide"
HELD_OUT_ROUGH = "v1_windy_rough_wide"


# ---- formatting ----------------------------------------------------------------------------------
def pct(rate: float, digits: int = 1) -> str:
    return f"{100 * rate:.{digits}f} %"


def pct_ci(rate: float, ci) -> str:
    return f"{100 * rate:.1f} % [{100 * ci[0]:.1f}, {100 * ci[1]:.1f}]"


def num(x: float) -> str:
    """A grid value as the paper writes it: 2.25, 1, 0.5."""
    return f"{x:g}"


def table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in rows]
    return "\n".join(lines)


# ---- the tables: one pure function each ----------------------------------------------------------
def reproduce_table(summary: dict, sweep_rows: list[dict]) -> str:
    """(a) of the README: `gull reproduce` against the paper (summary.json and sweep.csv)."""
    best = summary["best_fit"]
    ranked = sorted(sweep_rows, key=lambda r: float(r["J_m"]))
    nxt = ranked[1]
    n_cl = len({r["cl_max"] for r in sweep_rows})
    n_cd = len({r["cd_max"] for r in sweep_rows})
    points = list(summary["patterns"])
    where = " / ".join("(" + ", ".join(num(float(v)) for v in p.split(",")) + ")" for p in points)
    found = " / ".join(summary["patterns"][p].replace("_", " ") for p in points)
    counts = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in summary["pattern_counts"].items())
    over = summary["overshoot_m"]
    rows = [
        (
            "J minimum on the 0.25 grid of (C_l_max, C_d_max)",
            "(2.25, 1.25)",
            f"({num(best['cl_max'])}, {num(best['cd_max'])}), J = {best['J']:.3f} m "
            f"(next best {float(nxt['J_m']):.3f} m, at ({num(float(nxt['cl_max']))}, "
            f"{num(float(nxt['cd_max']))}))",
        ),
        (f"pattern at {where}", "falling / up and down / somersault", found),
        (f"pattern counts over the {n_cl} × {n_cd} grid", "(figure only)", counts),
        (
            "best fit flies past the landing point",
            "yes (Sec. 4)",
            f"{'yes' if over > 0 else 'no'}: {over:+.3f} m in x' at t = "
            f"{summary['model']['duration_s']:.2f} s",
        ),
    ]
    return table(("result", "paper", "`gull reproduce`"), rows)


def fit_table(fit: dict) -> str:
    """`gull fit` on the bundled flight: estimate, interval and verdict of every parameter."""
    rows = []
    for name, value in fit["estimates"].items():
        lo, hi = fit["ci95"].get(name) or (None, None)
        ci = f"[{'open' if lo is None else f'{lo:#.4g}'}, {'open' if hi is None else f'{hi:#.4g}'}]"
        why = fit.get("not_identified_because", {}).get(name)
        ok = fit["identified"][name]
        if ok is None:  # withheld: the residuals are structured (fit.json "keys")
            verdict = "not assessed: residuals structured"
        else:
            verdict = "identified" if ok else f"**not identified** ({why})"
        rows.append((f"`{name}`", f"{value:#.4g}", ci, verdict))
    head = "95 % interval (uncalibrated)" if fit.get("identified_withheld_because") else "95 % interval"
    return table(("parameter", "estimate", head, "verdict"), rows)


def fit_summary(fit: dict) -> str:
    """`gull fit`'s misfit, starts, bootstrap and time, as one sentence."""
    return (
        f"RMS misfit {fit['rms_m'] * 1000:.1f} mm; {fit['n_converged']} of {fit['n_starts']} starts "
        f"converged; {fit['n_boot']} bootstrap refits, {fit['n_boot_failed']} failed; "
        f"{fit['time_s']:.0f} s on the 2 cores." + _fit_diagnostics(fit.get("diagnostics"))
    )


def _fit_diagnostics(d: dict | None) -> str:
    """`gull fit`'s diagnostics (fit.json ``diagnostics``) as a sentence, or "" without them."""
    if not d:
        return ""
    verdict = (
        "calibrated" if d["intervals_calibrated"] else "**not calibrated**: the residuals are structured"
    )
    return (
        f" Diagnostics: reduced χ² {d['reduced_chi2']:.3g} against the {d['noise']} noise, smallest "
        f"Ljung-Box p {d['whiteness_p_min']:.2g} (threshold {d['whiteness_threshold']:.2g}); "
        f"intervals {verdict}."
    )


def _nominal_cell(row: dict) -> str:
    if row["success_rate"] == 1.0:
        verb = "perches" if "perched_rate" in row else "lands"
        return f"{verb}, {row['miss_median_m']:.3f} m, {row['speed_median_mps']:.2f} m/s"
    outcomes = {k[: -len("_rate")]: v for k, v in row.items() if k.endswith("_rate") and k != "success_rate"}
    worst = max(outcomes, key=outcomes.get)
    if worst == "overshot":
        return f"overshoots ({row['miss_median_m']:.3f} m)"
    return f"{worst}, {row['speed_median_mps']:.2f} m/s"


def v0_table(ev: dict) -> str:
    """(c) of the README: the committed v0 policies, 100 episodes per scenario (evaluation.json)."""
    rows = []
    for key, label in V0_POLICIES:
        r, w = ev[key]["randomized"], ev[key]["windy"]
        rows.append(
            (
                label,
                _nominal_cell(ev[key]["nominal"]),
                f"{pct(r['success_rate'], 0)} / {r['miss_median_m']:.3f} m / {r['speed_median_mps']:.2f} m/s",
                pct(w["success_rate"], 0),
            )
        )
    return table(
        ("policy", "nominal", "randomized: success / miss median / speed median", "windy: success"), rows
    )


def v1_table(ev: dict) -> str:
    """(c) of the README: v1 policies (seed 0) against the Oracle (foresight, best found)."""
    held = ev["scenarios"][HELD_OUT]["file"]
    rows = []
    for key, label in V1_POLICIES:
        r, w = ev[key]["randomized"], ev[key]["windy"]
        rows.append(
            (
                label,
                f"{pct_ci(r['success_rate'], r['success_ci95'])} / "
                f"{r['vs_oracle']['speed_regret_median_mps']:+.2f} m/s",
                f"{pct(w['success_rate'])} / {w['vs_oracle']['success_ratio']:.2f}",
                pct(ev[key]["gusty"]["success_rate"]),
                pct(ev[key][HELD_OUT]["success_rate"]),
            )
        )
    o_r, o_w = ev["oracle"]["randomized"], ev["oracle"]["windy"]
    rows.append(
        (
            "Oracle (foresight, best found)",
            f"{pct_ci(o_r['success_rate'], o_r['success_ci95'])}, {o_r['speed_median_success_mps']:.2f} m/s",
            pct_ci(o_w["success_rate"], o_w["success_ci95"]),
            "–",
            "–",
        )
    )
    header = (
        "policy",
        "randomized: success / speed − oracle's",
        "windy: success / ÷ oracle's",
        "gusty",
        f"held out (`--scenario-file {held}`)",
    )
    return table(header, rows)


def _iqm(ev: dict, algo: str, scenario: str, key: str):
    return ev["seeds"][algo]["iqm"][scenario][key]


def v1_goals_table(ev: dict) -> str:
    """The v1 goals: seed 0 (with its interval over episodes) and the IQM over seeds (over seeds)."""

    def seed0(algo, scenario, key):
        row = ev[algo][scenario]
        if key == "success_rate":
            return pct_ci(row["success_rate"], row["success_ci95"])
        if key == "miss_median_m":
            lo, hi = row["miss_median_ci95_m"]
            return f"{row[key]:.3f} m [{lo:.3f}, {hi:.3f}]"
        vs = row["vs_oracle"]
        if key == "speed_regret_median_mps":
            lo, hi = vs["speed_regret_median_ci95_mps"]
            return f"{vs[key]:.3f} m/s [{lo:.3f}, {hi:.3f}]"
        return f"{vs[key]:.3f}"

    def iqm(algo, scenario, key):
        q = _iqm(ev, algo, scenario, key)
        v, (lo, hi) = q["iqm"], q["ci95"]
        if key == "success_rate":
            return pct_ci(v, (lo, hi))
        unit = {"miss_median_m": " m", "speed_regret_median_mps": " m/s"}.get(key, "")
        return f"{v:.3f}{unit} [{lo:.3f}, {hi:.3f}]"

    def drop(algo, use_iqm):
        if use_iqm:
            w = _iqm(ev, algo, "windy", "success_rate")["iqm"]
            h = _iqm(ev, algo, HELD_OUT_ROUGH, "success_rate")["iqm"]
        else:
            w, h = ev[algo]["windy"]["success_rate"], ev[algo][HELD_OUT_ROUGH]["success_rate"]
        return f"{100 * (h - w):+.1f} points".replace("-", "−")

    goals = (
        ("*randomized* success", "≥ 97 %, lower end ≥ 95 %", "randomized", "success_rate"),
        ("*randomized* median miss", "≤ 0.03 m", "randomized", "miss_median_m"),
        (
            "*randomized* regret (speed − oracle's, both succeed), median",
            "≤ 0.10 m/s",
            "randomized",
            "speed_regret_median_mps",
        ),
        ("*windy* success ÷ oracle's, same episodes", "≥ 0.90", "windy", "success_ratio"),
        ("*gusty* success", "–", "gusty", "success_rate"),
        (f"held out `{HELD_OUT}` success", "–", HELD_OUT, "success_rate"),
    )
    rows = [
        (goal, target, seed0("ppo", s, k), iqm("ppo", s, k), seed0("sac", s, k), iqm("sac", s, k))
        for goal, target, s, k in goals
    ]
    rows.append(
        (
            f"held out `{HELD_OUT_ROUGH}` success − *windy* success",
            "within 5 points",
            drop("ppo", False),
            drop("ppo", True),
            drop("sac", False),
            drop("sac", True),
        )
    )
    header = ("goal", "target", "PPO seed 0", "PPO IQM, 5 seeds", "SAC seed 0", "SAC IQM, 5 seeds")
    return table(header, rows)


GAP_SCENARIOS = ("randomized", "windy")


def _mps(x) -> str:
    return "–" if x is None else f"{x:+.3f}"


def gap_table(ev: dict) -> str:
    """The decomposition's rows: success [Wilson or IQM interval], regret vs oracle and vs mpc."""
    gap = ev["gap"]
    header = ["row", "kind"]
    for sc in GAP_SCENARIOS:
        header += [f"{sc}: success", f"{sc}: regret vs oracle / vs mpc [m/s]"]
    names = [r["row"] for r in gap[GAP_SCENARIOS[0]]["rows"]]
    rows = []
    for name in names:
        cells = [name, next(r for r in gap[GAP_SCENARIOS[0]]["rows"] if r["row"] == name)["kind"]]
        for sc in GAP_SCENARIOS:
            r = next(x for x in gap[sc]["rows"] if x["row"] == name)
            cells.append(pct_ci(r["success_rate"], r["success_ci95"]))
            vs_m = "" if name in ("oracle", "mpc") else f" / {_mps(r.get('regret_vs_mpc_median_mps'))}"
            vs_o = "0" if name == "oracle" else _mps(r.get("regret_vs_oracle_median_mps"))
            cells.append(vs_o + vs_m)
        rows.append(cells)
    return table(header, rows)


def gap_shares(ev: dict) -> str:
    """The shares of the gap, in success points (positive: the first row does better)."""
    gap = ev["gap"]
    keys = list(gap[GAP_SCENARIOS[0]]["shares"])
    keys = [k for k in keys if k.endswith("points") or "_points[" in k]
    rows = []
    for k in keys:
        what = k.replace("_points", "").replace("[", " (").replace("]", ")")
        rows.append([what] + [f"{gap[sc]['shares'][k]:+.1f} points" for sc in GAP_SCENARIOS])
    return table(["share", *GAP_SCENARIOS], rows)


def training_table(records: dict[str, dict]) -> str:
    """Training wall time of every committed model (its .json's wall_time_s), budget 15 min."""
    rows = [(f"`{name}`", f"{r['timesteps']:,}", f"{r['wall_time_s']:.0f} s") for name, r in records.items()]
    return table(("model", "steps", "training wall time"), rows)


# ---- files -> blocks -----------------------------------------------------------------------------
def _json(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def _models() -> dict[str, dict]:
    out = {}
    for p in sorted((ROOT / "agents" / "models").glob("*_GullLanding-v*.json")):
        rec = _json(p)
        if "wall_time_s" in rec:
            out[p.stem] = {"wall_time_s": rec["wall_time_s"], "timesteps": rec["timesteps"]}
    return out


def build_blocks() -> dict[str, str]:
    with open(RESULTS / "reproduce" / "sweep.csv", newline="", encoding="utf-8") as f:
        sweep_rows = list(csv.DictReader(f))
    ev0 = _json(RESULTS / "evaluate-v0" / "evaluation.json")
    ev1 = _json(RESULTS / "evaluate-v1" / "evaluation.json")
    gap = _json(RESULTS / "gap-v1" / "evaluation.json")
    return {
        "gap": gap_table(gap),
        "gap-shares": gap_shares(gap),
        "reproduce": reproduce_table(_json(RESULTS / "reproduce" / "summary.json"), sweep_rows),
        "fit": fit_table(_json(RESULTS / "fit" / "fit.json")),
        "fit-summary": fit_summary(_json(RESULTS / "fit" / "fit.json")),
        "evaluate-v0": v0_table(ev0),
        "evaluate-v1": v1_table(ev1),
        "evaluate-v1-goals": v1_goals_table(ev1),
        "training": training_table(_models()),
    }


def replace_blocks(text: str, blocks: dict[str, str], names, page: str) -> tuple[str, list[str]]:
    """Text with each named block replaced; and the names whose content changed."""
    changed = []
    for name in names:
        pattern = re.compile(
            rf"(<!-- results:{re.escape(name)} -->\n)(.*?)(<!-- /results:{re.escape(name)} -->)", re.S
        )
        m = pattern.search(text)
        if m is None:
            raise SystemExit(f"{page}: no block <!-- results:{name} --> ... <!-- /results:{name} -->")
        new = blocks[name] + "\n"
        if m.group(2) != new:
            changed.append(name)
            text = text[: m.start(2)] + new + text[m.end(2) :]
    return text, changed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if a block differs")
    a = ap.parse_args(argv)
    blocks = build_blocks()
    stale = []
    for page, names in PAGES.items():
        path = ROOT / page
        text, changed = replace_blocks(path.read_text(encoding="utf-8"), blocks, names, page)
        stale += [f"{page}: results:{n}" for n in changed]
        if changed and not a.check:
            path.write_text(text, encoding="utf-8")
    for s in stale:
        print(("differs from data/results: " if a.check else "rewrote ") + s)
    return 1 if (a.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
