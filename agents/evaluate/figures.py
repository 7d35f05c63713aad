"""Figures of `gull evaluate` (matplotlib, Agg)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gull_env.core.constants import ALPHA_STALL_RAD  # noqa: E402

COLOURS = {
    "seagull": "deeppink",
    "ppo": "tab:blue",
    "sac": "tab:green",
    "glide": "tab:gray",
    "flare": "tab:orange",
}
NOTE = "reference start/buoy from the reference flight (a reconstruction, not measured data)"


def _c(name):
    return COLOURS.get(name)


def _reference_flight(flight):
    """``flight``, or by default GullLanding-v0's (the reference flight v1)."""
    if flight is not None:
        return flight
    from gull_env.core.flight import load_reference_flight_v1

    return load_reference_flight_v1()


def _config(runs):
    """The env configuration of the runs (their first; None for runs without one)."""
    return next((run.get("config") for run in runs.values()), None)


def _nominal_names(runs, names):
    return [n for n in names if (n, "nominal") in runs]


def alpha_figure(path, runs, names, flight=None, oracle=None):
    """alpha(t) of each policy's nominal episode, one panel per policy (small multiples, shared axes),
    each over the seagull's trace (``flight``; default v0's), pi/8 and, when given, ``oracle``
    = (t [s], alpha [rad], success) of the nominal Oracle (foresight, best found)."""
    flight = _reference_flight(flight)
    shown = _nominal_names(runs, names) or [None]
    cols = min(3, len(shown))
    rows = -(-len(shown) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 2.8 * rows + 0.6), sharex=True, sharey=True, squeeze=False
    )
    for ax, name in zip(axes.flat, shown, strict=False):
        ax.plot(
            flight.t,
            flight.alpha,
            color="deeppink",
            lw=4,
            alpha=0.25,
            label="seagull's trace (reconstruction)",
        )
        if oracle is not None:
            t, a, ok = oracle
            ax.step(
                t,
                a,
                where="post",
                color="k",
                lw=1.0,
                ls=":",
                label=f"Oracle (foresight, best found): commands ({'success' if ok else 'none found'})",
            )
        if name is not None:
            run = runs[(name, "nominal")]
            tr = np.array(run["traces"][0])
            ax.step(
                tr[:, 0],
                tr[:, 1],
                where="post",
                color=_c(name) or "tab:purple",
                lw=1.6,
                label=f"{name} (flown alpha): {run['outcome'][0]}",
            )
            ax.set_title(name, fontsize=9)
        ax.axhline(ALPHA_STALL_RAD, color="k", ls="--", lw=0.8, label="pi/8 (stall)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="upper left")
    for k, ax in enumerate(axes.flat):
        if k >= len(shown):
            ax.set_visible(False)
        elif k + cols >= len(shown):  # the lowest panel of its column
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("t [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("alpha [rad]")
    fig.suptitle(f"Angle of attack, nominal episode: one panel per policy\n{NOTE}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def trajectory_figure(path, runs, names, flight=None):
    """Paths of the nominal and 5 randomized episodes, with ``flight`` (default v0's) and the buoy."""
    flight = _reference_flight(flight)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(flight.x, flight.z, color="deeppink", lw=4, alpha=0.25, label="reference flight (reconstruction)")
    for name in names:
        for scen, ls in (("nominal", "-"), ("randomized", ":")):
            if (name, scen) not in runs:
                continue
            for k, tr in enumerate(runs[(name, scen)]["traces"][: (1 if scen == "nominal" else 5)]):
                tr = np.array(tr)
                ax.plot(
                    tr[:, 2],
                    tr[:, 3],
                    color=_c(name),
                    ls=ls,
                    lw=1.2,
                    label=f"{name} ({scen})" if k == 0 else None,
                )
    xb, zb = flight.landing_point
    cfg = _config(runs)
    radius = getattr(cfg, "buoy_radius_m", None)
    if radius is not None:  # GullLanding-v1: the buoy's body and the perch zone on its top
        xb, zb = cfg.buoy_m
        ax.add_patch(
            plt.Rectangle(
                (xb - radius, cfg.water_z_m),
                2 * radius,
                zb - cfg.water_z_m,
                color="0.35",
                label=f"buoy body (radius {radius:g} m)",
            )
        )
        ax.plot(
            [xb - cfg.perch_radius_m, xb + cfg.perch_radius_m],
            [zb, zb],
            color="tab:green",
            lw=3,
            label=f"perch zone (within {cfg.perch_radius_m:g} m of the centre)",
        )
    elif cfg is not None:  # GullLanding-v0: a point target; success within the capture radius
        xb, zb = cfg.buoy_m
        ax.add_patch(
            plt.Circle(
                (xb, zb),
                cfg.capture_radius_m,
                fill=False,
                color="tab:green",
                lw=1.5,
                label=f"capture radius {cfg.capture_radius_m:g} m (v0: no buoy body)",
            )
        )
    ax.plot(xb, zb, "kv", ms=9, label="buoy top")
    ax.axhline(0.0, color="tab:blue", lw=2, alpha=0.5)
    ax.set_xlabel("x' [m]")
    ax.set_ylabel("z [m]")
    ax.set_ylim(-0.2, 2.6)
    ax.set_title(f"Trajectories against the buoy (nominal solid, 5 randomized dotted)\n{NOTE}", fontsize=9)
    ax.legend(fontsize=7, loc="lower left", ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: colours and markers of the outcomes (the env's names); any other outcome gets the last ones
OUTCOME_STYLE = {
    "perched": ("tab:green", "o"),
    "landed": ("tab:green", "o"),
    "struck": ("tab:red", "x"),
    "ditched": ("tab:blue", "v"),
    "overshot": ("tab:orange", ">"),
    "out_of_bounds": ("tab:purple", "s"),
    "somersault": ("tab:brown", "*"),
    "time_limit": ("tab:gray", "+"),
    "diverged": ("k", "d"),
}
#: the miss axis is symlog: linear within this [m] (0 is shown), logarithmic beyond
MISS_LINTHRESH_M = 0.01


def _outcome_order(name):
    """Outcomes in the order of :data:`OUTCOME_STYLE` (others after them, by name)."""
    order = list(OUTCOME_STYLE)
    return (order.index(name), "") if name in order else (len(order), name)


def _outcome_style(name):
    return OUTCOME_STYLE.get(name, ("tab:olive", "P"))


def distribution_figure(path, runs, names, scenarios):
    """Every episode's miss distance (symlog axis) and end speed, one dot per episode, per policy and
    scenario, coloured and shaped by its outcome; no binning, nothing left out."""
    scen = list(scenarios)
    cfg = _config(runs)
    if getattr(cfg, "perch_radius_m", None) is not None:
        radius, what = cfg.perch_radius_m, "perch radius"
    else:
        radius, what = getattr(cfg, "capture_radius_m", 0.2), "capture radius"
    safe = getattr(cfg, "safe_speed_mps", None)
    shown = [n for n in names if any((n, s) in runs for s in scen)]
    fig, axes = plt.subplots(
        len(scen), 2, figsize=(12.5, 0.45 * max(len(shown), 2) * len(scen) + 1.4 * len(scen)), squeeze=False
    )
    rng = np.random.default_rng(0)  # the vertical jitter only
    for r, s in enumerate(scen):
        seen: dict = {}
        present = [str(o) for n in shown if (n, s) in runs for o in runs[(n, s)]["outcome"]]
        lanes = {o: j for j, o in enumerate(sorted(set(present), key=_outcome_order))}
        width = 0.8 / max(len(lanes), 1)  # each outcome its own lane in the policy's band
        for y, name in enumerate(shown):
            if (name, s) not in runs:
                continue
            run = runs[(name, s)]
            outcome = np.asarray(run["outcome"]).astype(str)
            lane = np.array([lanes[o] for o in outcome], dtype=float)
            ys = y - 0.4 + width * (lane + 0.5) + rng.uniform(-0.35, 0.35, outcome.size) * width
            for c, values in enumerate((run["miss_distance_m"], run["speed_mps"])):
                values = np.asarray(values)
                for o in dict.fromkeys(outcome):
                    colour, marker = _outcome_style(o)
                    sel = outcome == o
                    axes[r, c].scatter(values[sel], ys[sel], s=7, c=colour, marker=marker, alpha=0.5, lw=0.6)
                    seen[o] = seen.get(o, 0) + (int(sel.sum()) if c == 0 else 0)
        seen = dict(sorted(seen.items(), key=lambda kv: lanes[kv[0]]))
        for c in range(2):
            ax = axes[r, c]
            ax.set_yticks(range(len(shown)), shown)
            ax.set_ylim(len(shown) - 0.4, -0.6)  # the first policy on top
            ax.margins(x=0.04)
            ax.grid(alpha=0.3)
            ax.set_ylabel(s)
        axes[r, 0].set_xscale("symlog", linthresh=MISS_LINTHRESH_M, linscale=0.5)
        axes[r, 0].axvline(radius, color="k", ls=":", lw=0.8)
        axes[r, 0].set_xlim(left=0.0)
        axes[r, 0].set_xlabel(f"miss distance at the end [m] ({what} {radius:g} m dotted)", fontsize=8)
        if safe is not None:
            axes[r, 1].axvline(safe, color="k", ls=":", lw=0.8)
        axes[r, 1].set_xlabel(
            "speed at the end [m/s]" + (f" (safe speed {safe:g} m/s dotted)" if safe else ""), fontsize=8
        )
        handles = [
            plt.Line2D(
                [], [], ls="", marker=_outcome_style(o)[1], color=_outcome_style(o)[0], label=f"{o} ({k})"
            )
            for o, k in seen.items()
        ]
        axes[r, 1].legend(
            handles=handles,
            fontsize=7,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            title="outcome (episodes)",
            title_fontsize=7,
        )
    fig.suptitle(
        "Every evaluation episode, one dot each, one lane per outcome (vertical jitter only); "
        f"miss axis symlog (linear below {MISS_LINTHRESH_M} m, logarithmic above)\n{NOTE}",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def gap_figure(path, gap: dict, regrets: dict) -> None:
    """The gap decomposition: per scenario, each row's success with its interval (left) and every
    episode's touchdown-speed regret against the oracle where both succeed, with the median (right).

    ``gap``: evaluation.json's ``gap``; ``regrets``: {scenario: {row: per-episode regrets [m/s]}}.
    Nothing is clipped: the regret axis spans every point.
    """
    scenarios = list(gap)
    fig, axes = plt.subplots(len(scenarios), 2, figsize=(11, 3.2 + 2.2 * len(scenarios)), squeeze=False)
    rng = np.random.default_rng(0)  # jitter of the strip plot only
    for (ax_s, ax_r), name in zip(axes, scenarios, strict=True):
        rows = gap[name]["rows"]
        y = np.arange(len(rows))[::-1]
        for yi, r in zip(y, rows, strict=True):
            lo, hi = r["success_ci95"]
            p = 100 * r["success_rate"]
            colour = (
                "black" if r["row"] == "oracle" else ("tab:red" if r["row"].startswith("mpc") else "tab:blue")
            )
            ax_s.errorbar(p, yi, xerr=[[p - 100 * lo], [100 * hi - p]], fmt="o", color=colour, capsize=3)
            pts = np.asarray(regrets.get(name, {}).get(r["row"], []), dtype=float)
            if pts.size:
                ax_r.plot(pts, yi + rng.uniform(-0.25, 0.25, pts.size), ".", ms=3, alpha=0.4, color=colour)
                ax_r.plot(np.median(pts), yi, "|", ms=16, mew=2.5, color="black")
        labels = [f"{r['row']} ({r['kind']})" for r in rows]
        for ax in (ax_s, ax_r):
            ax.set_yticks(y)
            ax.set_ylim(-0.7, len(rows) - 0.3)
            ax.grid(axis="x", alpha=0.3)
        ax_s.set_yticklabels(labels, fontsize=8)
        ax_r.set_yticklabels([])
        ax_s.set_xlabel("success [%] (Wilson 95 %; IQM rows: bootstrap over seeds)")
        ax_r.set_xlabel("speed regret vs oracle where both succeed [m/s]; |: median")
        ax_r.axvline(0.0, color="gray", lw=0.8)
        n = rows[0]["n_episodes"]
        ax_s.set_title(f"{name}: {n} episodes, the same seeds for every row", fontsize=10, loc="left")
    fig.suptitle("The gap to the oracle: foresight (oracle vs MPC), model (MPC variants), learning (agents)")
    fig.text(0.01, 0.005, NOTE, fontsize=7, color="gray")
    fig.tight_layout(rect=(0, 0.02, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)
