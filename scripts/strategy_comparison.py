"""Each policy's alpha(t) against the seagull's trace and the oracle's programs, nominal start.

Usage:
    gull evaluate --env-id GullLanding-v1 --scenarios nominal --out EVAL
    gull oracle --env-id GullLanding-v1 --objective OBJ --nominal --out ORACLE/OBJ   # each objective
    python scripts/strategy_comparison.py --eval EVAL --oracle-dir ORACLE --out DIR [--force]

Writes DIR/strategy.json (every measure of every program, replayed in the env) and
DIR/strategy.png (one panel per program, the seagull's trace in grey behind each). The seagull's
trace is the bundled reference flight's: a reconstruction, not measured data.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.strategy import episode_programs, flight_measures, replay_measures  # noqa: E402
from gull_env.core.outputs import dumps_json, staged_dir  # noqa: E402

FILES = ("strategy.json", "strategy.png")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--eval", required=True, help="a gull evaluate output directory (with episodes/)")
    p.add_argument("--oracle-dir", default=None, help="directory of nominal oracle.json files (any depth)")
    p.add_argument("--env-id", default="GullLanding-v1")
    p.add_argument("--out", required=True)
    p.add_argument("--force", action="store_true")
    a = p.parse_args(argv)
    from gull_env.control.oracle_episode import EpisodeSpec
    from gull_env.core.flight import load_reference_flight, load_reference_flight_v1

    spec = EpisodeSpec(a.env_id, {}, None, {"nominal": True})
    rows = {}
    for path in sorted((Path(a.eval) / "episodes").glob("*.nominal.json")):
        data = episode_programs(path)
        name = data["header"].get("policy", path.stem)
        rows[name] = replay_measures(spec, data["rows"][0]["alpha_program"])
    for path in sorted(Path(a.oracle_dir).rglob("oracle.json")) if a.oracle_dir else ():
        data = episode_programs(path)
        if data["header"].get("env_id") != a.env_id or data["header"].get("scenario") != "nominal":
            continue
        name = f"oracle: {data['header'].get('objective')}"
        rows[name] = replay_measures(spec, data["rows"][0]["alpha_program"])
    if not rows:
        raise SystemExit(f"--eval {a.eval}: no episodes/*.nominal.json (run gull evaluate with nominal)")
    flight = load_reference_flight() if a.env_id != "GullLanding-v0" else load_reference_flight_v1()
    seagull = flight_measures(flight)
    out = Path(a.out)
    with staged_dir(out, force=a.force, where=f"--out {out}", names=FILES) as tmp:
        record = {"env_id": a.env_id, "seagull (reconstruction)": seagull, "programs": rows}
        (tmp / "strategy.json").write_text(dumps_json(record, source="strategy.json"), encoding="utf-8")
        _figure(tmp / "strategy.png", rows, flight, spec.venv(1).config.frame_dt_s)
    for name, r in rows.items():
        onset = "never" if r["flare_onset_s"] is None else f"{r['flare_onset_s']:.3f} s"
        print(
            f"{name:>24}: {r['outcome']}, {r['touchdown_speed_mps']:.3f} m/s "
            f"at {r['touchdown_time_s']:.3f} s; "
            f"flare {onset}, holds pi/8 {100 * r['hold_fraction']:.0f} % before; "
            f"stall {r['stall_time_s']:.3f} s / {r['stall_distance_m']:.2f} m"
        )
    s = seagull
    print(
        f"{'seagull (reconstruction)':>24}: lands at {s['touchdown_time_s']:.3f} s; "
        f"flare {s['flare_onset_s']:.3f} s, "
        f"holds pi/8 {100 * s['hold_fraction']:.0f} % before; stall {s['stall_time_s']:.3f} s / "
        f"{s['stall_distance_m']:.2f} m"
    )
    print(f"wrote {out}/strategy.json and strategy.png")
    return 0


def _figure(path, rows, flight, dt):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = list(rows)
    ncol = 3
    nrow = -(-len(names) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 2.6 * nrow), sharex=True, sharey=True)
    axes = np.atleast_1d(axes).ravel()
    tf = np.asarray(flight.t) - flight.t[0]
    for ax, name in zip(axes, names, strict=False):
        r = rows[name]
        n = max(len(r["path_m"]) - 1, 1)
        t = np.arange(n) * dt
        ax.plot(tf, flight.alpha, color="0.7", lw=2, label="seagull (reconstruction)")
        ax.step(t, r["alpha_rad"][:n], where="post", color="C0", lw=1.2, label=name)
        ax.axhline(np.pi / 8, color="k", ls=":", lw=0.8)
        title = f"{name}: {r['outcome']}, {r['touchdown_speed_mps']:.2f} m/s"
        title += f", stall {r['stall_distance_m']:.2f} m"
        ax.set_title(title, fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes[len(names) :]:
        ax.set_visible(False)
    for ax in axes[::ncol]:
        ax.set_ylabel("alpha [rad]")
    for ax in axes[-ncol:]:
        ax.set_xlabel("time [s]")
    axes[0].legend(fontsize=7, loc="upper left")
    title = "alpha(t) from the nominal start; dotted: pi/8 (stall); grey: the reference flight"
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
