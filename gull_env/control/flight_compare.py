"""The criterion comparison's pieces: a flight as the comparison sees it, the windowed solve, a
candidate's row (used by :mod:`gull_env.control.oracle_flight` and the positive control,
:mod:`gull_env.control.criterion_control`). The method: oracle_flight's docstring.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..core.files import load_json
from ..core.flight import REFERENCE_FLIGHT_PATH, REFERENCE_TRUTH_PATH
from .criterion import (
    air_alpha,
    end_velocity,
    frame_wind_at,
    in_window,
    path_measures,
    smoothed_path,
    span_rmse,
)
from .oracle import (
    FAILED,
    OracleOptions,
    ProgramPool,
    check_objective,
    check_rate_limit,
    search_pool,
    solve_episode,
)
from .oracle_episode import EpisodeSpec, replay, setup_episode, warm_programs
from .oracle_model import casadi

__all__ = [
    "CRITERIA",
    "LAMBDA_GRID",
    "LAMBDA_DEFAULT",
    "DEFAULT_SPEED_TOL_MPS",
    "MAX_TRUTH_BYTES",
    "Measured",
    "assumed_env_kwargs",
    "flight_env_kwargs",
    "measure_flight",
    "solve_in_window",
    "flown",
    "candidate_row",
    "criteria_for",
    "run_tasks",
    "windowed",
    "compare_measured",
    "ENV_ID",
]

#: every criterion compared (min_speed only while the touchdown speed is free)
CRITERIA = ("min_speed", "stall_distance", "stall_time", "time", "weighted")
#: the lambdas [1/s] (weighted: speed + lambda * stall distance) the positive control chooses among
LAMBDA_GRID = (0.05, 0.2, 1.0)
#: lambda without a positive control, and the one the control plants (the old in-sample fit's value)
LAMBDA_DEFAULT = 0.2
#: the flight's touchdown speed +- this [m/s]. A criterion that gains from a fast touchdown
#: (stall_distance) ends at the window's top, so this is the speed offset it may take: 0.1 m/s,
#: about the RMS error of the touchdown-speed estimate the positive control measured on the bundled
#: flight (0.087 m/s under 3 mm of tracking noise). At 0.25 m/s, `time` perched 0.46 s earlier.
DEFAULT_SPEED_TOL_MPS = 0.1
#: the bundled flight's truth file is a few kB; a larger one is refused before it is read
MAX_TRUTH_BYTES = 1024 * 1024
ENV_ID = "GullLanding-v1"


@dataclass(frozen=True, eq=False)
class Measured:
    """A flight as the comparison sees it: times from 0, tracked positions, air-relative alpha."""

    t: np.ndarray
    xz: np.ndarray
    alpha_air: np.ndarray
    alpha_ground: np.ndarray
    speed_mps: float  # touchdown speed (criterion.end_velocity at the last frame)
    spec: EpisodeSpec  # the env started where the flight starts, ending at its last frame
    frame_dt_s: float
    source: str

    def row(self) -> dict:
        """The flight's row, with the keys of a candidate's (position error 0: itself)."""
        return {
            "success": None,
            "in_speed_window": None,
            "touchdown_speed_mps": self.speed_mps,
            **path_measures(self.t, self.xz, self.alpha_air),
            "position_rmse_m": 0.0,
            "alpha_program": None,
        }


def assumed_env_kwargs(path) -> dict:
    """The coefficients and wind the comparison assumes: the bundled flight's hidden truth, else {}
    (the env's defaults: the paper's coefficients, still air)."""
    truth = Path(REFERENCE_TRUTH_PATH)
    if path is None or Path(path).resolve() != Path(REFERENCE_FLIGHT_PATH).resolve() or not truth.exists():
        return {}
    c = load_json(truth, limit_bytes=MAX_TRUTH_BYTES)["truth_choices"]
    return {
        "cl_max": c["cl_max"],
        "cd_max": c["cd_max"],
        "cd0": c["cd0"],
        "wind_mps": (-c["headwind_mps"], c["updraft_mps"]),
        "gust_mps": -c["gust_mps"],  # the truth's gust blows towards -x'
        "gust_start_s": max(c["gust_peak_s"] - 0.5 * c["gust_len_s"], 0.0),
        "gust_length_s": c["gust_len_s"],
    }


def flight_env_kwargs(flight, path) -> dict:
    """GullLanding-v1 keyword arguments that start where ``flight`` starts (and, bundled: its truth)."""
    return dict(measure_flight(flight, assumed_env_kwargs(path)).spec.env_kwargs)


def measure_flight(flight, base_kwargs: dict | None = None) -> Measured:
    """``flight`` (a Flight) measured under ``base_kwargs`` (the assumed coefficients and wind)."""
    t = np.asarray(flight.t, dtype=np.float64) - float(flight.t[0])
    xz = np.column_stack([flight.x, flight.z]).astype(np.float64)
    _, vel = smoothed_path(t, xz[:, 0], xz[:, 1], source=flight.source)
    p0, v0 = end_velocity(t, xz, "first")
    kw = {
        **(base_kwargs or {}),
        "start_m": (float(p0[0]), float(p0[1])),
        "v0_mps": (float(v0[0]), float(v0[1])),
        "buoy_m": (float(xz[-1, 0]), float(xz[-1, 1])),
    }
    alpha0 = float(flight.alpha[0])
    ep = setup_episode(EpisodeSpec(ENV_ID, {**kw, "alpha0_rad": alpha0}, None, {"nominal": True}))
    dt = float(ep.config.frame_dt_s)
    a_air = air_alpha(flight.alpha, vel, frame_wind_at(t, ep.wind, dt))
    spec = EpisodeSpec(ENV_ID, {**kw, "alpha0_rad": float(a_air[0])}, None, {"nominal": True})
    speed = float(math.hypot(*end_velocity(t, xz, "last")[1]))
    return Measured(t, xz, a_air, np.asarray(flight.alpha, float), speed, spec, dt, flight.source)


def windowed(spec: EpisodeSpec, window) -> EpisodeSpec:
    """``spec`` with the env's success limited to touchdown speeds up to the window's top."""
    if window is None:
        return spec
    return replace(spec, env_kwargs={**spec.env_kwargs, "safe_speed_mps": float(window[1])})


class _WindowPool(ProgramPool):
    """The search's pool, with a success slower than ``low`` [m/s] ranked as a failure."""

    def __init__(self, *args, low: float, **kwargs):
        super().__init__(*args, **kwargs)
        self.low = low

    def key(self, rep: dict) -> np.ndarray:
        key = super().key(rep)
        slow = rep["success"] & (rep["speed_mps"] < self.low - 1e-6)
        return np.where(slow, FAILED + (self.low - rep["speed_mps"]), key)


def solve_in_window(spec: EpisodeSpec, objective: str, lam: float, opts: OracleOptions, window) -> dict:
    """The oracle's row for ``objective`` with the touchdown speed in ``window`` (lo, hi) (None: free).

    The top of the window is the env's ``safe_speed_mps`` (a row of the NLP, and the env's success);
    the bottom a filter on the search's replayed candidates (module docstring). The row's
    ``success`` is True only if the returned program touches down inside the window.
    """
    if window is None:
        return solve_episode(spec, objective, lam, opts)
    check_objective(objective, lam)
    casadi()
    spec = windowed(spec, window)
    ep = setup_episode(spec)
    check_rate_limit(ep.config, opts)
    n_max, rate = int(ep.config.max_frames), opts.max_alpha_rate_radps
    step = None if rate is None else rate * ep.config.frame_dt_s
    pool = _WindowPool(spec, n_max, objective, lam, step, low=float(window[0]))
    pool.add(list(warm_programs(ep, opts.n_random, 0)), "warm")
    row = search_pool(pool, ep, spec, opts, objective, lam)
    row["success"] = row["success"] and in_window(row["touchdown_speed_mps"], window)
    return row


def flown(spec: EpisodeSpec, program) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """(t, positions, alpha, replay) of ``program`` flown in the env: the frame ends until the event,
    the event last; alpha each frame's command (held), the last repeated at the event."""
    prog = np.asarray(program, dtype=np.float64).ravel()
    rep = replay(spec, prog[None])
    frames = int(rep["frames"][0])
    if frames == 0:  # no event before the env's last frame: only the start is known
        return np.zeros(1), rep["path"][0][:1], prog[:1], rep
    path = rep["path"][0][: frames + 1]
    t = np.append(np.arange(frames) * _frame_dt(spec), rep["time_s"][0])
    t[-1] = max(t[-1], t[-2] + 1e-9)  # an event at the very start of its frame
    cmds = np.append(prog, np.full(max(frames - prog.size, 0), prog[-1]))[:frames]
    return t, path, np.append(cmds, cmds[-1]), rep


def _frame_dt(spec: EpisodeSpec) -> float:
    venv = spec.venv(1)
    return float(venv.config.frame_dt_s)


def candidate_row(measured: Measured, spec: EpisodeSpec, row: dict, window) -> dict:
    """A solution's row: its replay measured exactly as the flight is, scored over the same span."""
    t, path, alpha, rep = flown(spec, row["alpha_program"])
    speed = float(rep["speed_mps"][0])
    ok = bool(rep["success"][0]) and in_window(speed, window)
    dt_grid = float(np.median(np.diff(measured.t)))
    return {
        "success": ok,
        "in_speed_window": in_window(speed, window),
        "touchdown_speed_mps": speed,
        **path_measures(t, path, alpha),
        "position_rmse_m": span_rmse(measured.t, measured.xz, t, path, dt_grid) if ok else None,
        "alpha_program": [float(a) for a in row["alpha_program"]],
    }


def criteria_for(window) -> tuple[str, ...]:
    """The criteria compared: all, less min_speed while the touchdown speed is constrained."""
    return CRITERIA if window is None else tuple(c for c in CRITERIA if c != "min_speed")


def _call(task):
    solve, spec, objective, lam, opts, window = task
    return solve(spec, objective, lam, opts, window)


def run_tasks(tasks: list, workers: int | None = 1) -> list:
    """Each task's row, in order: (solve, spec, objective, lambda, opts, window) on ``workers``
    processes (None: every core; 1: in this process)."""
    workers = min(len(tasks), workers or len(os.sched_getaffinity(0)))
    if workers <= 1:
        return [_call(t) for t in tasks]
    with ProcessPoolExecutor(workers) as pool:
        return list(pool.map(_call, tasks))


def compare_measured(measured: Measured, lam: float, opts, window, solve=solve_in_window, workers=1) -> dict:
    """Every criterion's row (weighted at ``lam``) against ``measured``, within ``window``."""
    spec = windowed(measured.spec, window)
    names = criteria_for(window)
    tasks = [(solve, spec, c, lam if c == "weighted" else 0.0, opts, window) for c in names]
    rows = run_tasks(tasks, workers)
    return {c: candidate_row(measured, spec, r, window) for c, r in zip(names, rows, strict=True)}
