"""Oracle (foresight, best found): optimal control of one GullLanding episode, replayed in the env.

For one episode (its start, wind, gust and turbulence known in advance), find the alpha program
-- one command per frame, the env's action -- that lands (v0) or perches (v1) successfully and
minimises an objective: ``min_speed`` (touchdown speed), ``stall_distance`` / ``stall_time``
(distance / time flown with alpha above pi/8, after Kleinheerenbrink et al. 2022), ``time``, or
``weighted`` (speed + lambda * stall distance). The solve is multiple shooting on CasADi/Ipopt
(:mod:`gull_env.control.oracle_nlp`) with the event in a given sub-step (free final time: a line
search over that sub-step), started from the best of many warm-start programs, each stage fixed
on one linear piece of the coefficients and switched where a piece edge binds
(:mod:`gull_env.control.oracle_solve`). Every answer is replayed in the env's own kernel and the
replayed outcome is what is reported; the warm starts compete too, so a successful warm start
is never lost.

What it is: a lower estimate of the foresight optimum (a local search from many starts, not a
proof); an upper reference for a causal policy only as far as the search is complete.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .oracle_episode import Episode, EpisodeSpec, replay, setup_episode, warm_programs
from .oracle_model import OBJECTIVES, casadi
from .oracle_solve import solve_event

__all__ = [
    "OracleOptions",
    "ProgramPool",
    "search_pool",
    "DEFAULT_OPTIONS",
    "THOROUGH_OPTIONS",
    "solve_episode",
    "objective_values",
    "check_objective",
    "check_max_alpha_rate",
    "check_rate_limit",
    "limit_rate",
    "OBJECTIVES",
]

#: the largest step [sub-steps] of the line search over the event's sub-step
MAX_STEP = 32
#: while nothing has succeeded, the search steps FAIL_STEP sub-steps at a time, further out after each miss
FAIL_STEP = 4
#: sort keys from here up are failures (ProgramPool.key); among them, a gain counts from FAIL_GAIN (m, m/s)
FAILED = 1e3
FAIL_GAIN = 1e-3
#: event sub-steps solved at most in one search
MAX_SOLVES = 40


def check_max_alpha_rate(rate, name: str = "max_alpha_rate_radps"):
    """``rate`` (None: no limit) as a finite float > 0 [rad/s]; ValueError naming ``name``."""
    if rate is None:
        return None
    if isinstance(rate, bool) or not isinstance(rate, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a number of rad/s, got {rate!r}")
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"{name} must be a finite rate > 0 [rad/s], got {rate!r}")
    return float(rate)


@dataclass(frozen=True)
class OracleOptions:
    """Settings of the search (hashable)."""

    max_alpha_rate_radps: float | None = None  # an extra limit on |d alpha / dt| between frames
    eps_rad: float = 0.03  # corner width of the smoothed coefficients
    n_random: int = 8  # random warm-start programs
    n_starts: int = 2  # distinct warm starts, each searched over the event's sub-step
    smooth_start: bool = True  # the best start's search begins with a solve of the smoothed model
    both_starts: bool = False  # every start is searched twice: from the smoothed and the exact model
    smooth_all: bool = False  # every sub-step tried begins with a solve of the smoothed model
    max_iter: int = 150  # Ipopt iterations per solve on the exact pieces
    smooth_max_iter: int = 40  # per solve of the smoothed model (an explorer: its answer is polished)
    mode_rounds: int = 6  # solves per event sub-step, each with the pieces the last one pushed into
    patience: int = 2  # sub-steps tried past the best, in each direction of the line search
    fail_patience: int = 5  # while nothing succeeded: steps of FAIL_STEP sub-steps tried past the best
    ipopt: tuple = ()  # extra Ipopt options, (name, value) pairs
    compiled: bool = True  # derivatives through one compiled frame where a C compiler works (oracle_chain)
    elastic: bool = False  # path, event, region rows relaxed by penalised slacks (faster; may miss landings)

    def __post_init__(self):
        check_max_alpha_rate(self.max_alpha_rate_radps)


#: the default search
DEFAULT_OPTIONS = OracleOptions()
#: ``--thorough``: four starts, each searched from the smoothed and from the exact model
THOROUGH_OPTIONS = OracleOptions(n_starts=4, both_starts=True, patience=3)


def check_objective(objective: str, lam: float = 0.0) -> None:
    """ValueError naming the argument for an unknown objective or a negative / non-finite lambda."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if not (np.isfinite(lam) and lam >= 0):
        raise ValueError(f"lambda must be a finite number >= 0, got {lam!r}")


def check_rate_limit(config, opts: OracleOptions) -> None:
    """ValueError if ``opts`` limits the rate of an env (``config``: its EnvConfig) whose actions are
    rates: there the env's own max_alpha_rate_radps is the limit."""
    if opts.max_alpha_rate_radps is not None and getattr(config, "action_mode", "alpha") != "alpha":
        raise ValueError(
            f"max_alpha_rate_radps {opts.max_alpha_rate_radps}: the env's action_mode is "
            f"{config.action_mode!r}, whose own max_alpha_rate_radps limits the rate; the extra limit "
            "is for action_mode 'alpha'"
        )


def limit_rate(program: np.ndarray, step: float | None) -> np.ndarray:
    """``program`` with every change from one frame to the next held to at most ``step`` [rad]
    (each command moved towards the last one kept); ``step`` None: ``program`` itself."""
    if step is None:
        return program
    out = np.array(program, dtype=np.float64)
    for k in range(1, out.size):
        out[k] = min(max(out[k], out[k - 1] - step), out[k - 1] + step)
    return out


def objective_values(rep: dict, objective: str, lam: float = 0.0) -> np.ndarray:
    """The objective of each replayed program (lower is better), from the env's replay."""
    if objective == "min_speed":
        return rep["speed_mps"]
    if objective == "stall_distance":
        return rep["stall_distance_m"]
    if objective == "stall_time":
        return rep["stall_time_s"]
    if objective == "time":
        return rep["time_s"]
    return rep["speed_mps"] + lam * rep["stall_distance_m"]


def _pad(programs: list, length: int) -> np.ndarray:
    return np.array(
        [
            np.resize(p, length) if p.size >= length else np.append(p, [p[-1]] * (length - p.size))
            for p in programs
        ]
    )


class ProgramPool:
    """Every program tried, its replay in the env, and how it was found (the search's candidates;
    the flight comparison and the causal MPC rank theirs in one too)."""

    def __init__(self, spec: EpisodeSpec, n_max: int, objective: str, lam: float, step: float | None = None):
        self.spec, self.n_max, self.objective, self.lam = spec, n_max, objective, lam
        self.step = step  # the largest change of alpha from one frame to the next [rad], or None
        self.programs: list = []
        self.methods: list = []
        self.rep: dict | None = None

    def add(self, programs: list, method: str) -> dict:
        """Replay ``programs`` (each held to the rate limit first) in the env and keep them; their replay."""
        rows = _pad([limit_rate(np.asarray(p, dtype=np.float64), self.step) for p in programs], self.n_max)
        rep = replay(self.spec, rows)
        self.programs += list(rows)
        self.methods += [method] * len(rows)
        rep.pop("path")
        self.rep = rep if self.rep is None else {k: np.concatenate([self.rep[k], rep[k]]) for k in rep}
        return rep

    def key(self, rep: dict) -> np.ndarray:
        """Sort key, lower is better: successes by objective, then landings by speed, then by miss."""
        value = objective_values(rep, self.objective, self.lam)
        goal = np.isin(rep["outcome"], ("landed", "perched"))
        return np.where(rep["success"], value, np.where(goal, 1e3 + rep["speed_mps"], 1e6 + rep["miss_m"]))

    def best(self) -> int:
        return int(np.argmin(self.key(self.rep)))

    def starts(self, k: int) -> list:
        """The ``k`` best programs that ended in an event, each in another frame than those before it."""
        chosen, frames = [], set()
        for i in np.argsort(self.key(self.rep), kind="stable"):
            f = int(self.rep["frames"][i])
            if f not in frames and self.rep["segment"][i] > 0:
                chosen.append(int(i))
                frames.add(f)
            if len(chosen) == k:
                break
        return chosen


def _search(
    pool: ProgramPool, ep: Episode, i_start: int, opts: OracleOptions, seen: dict, smooth: bool
) -> None:
    """Solves from pool program ``i_start``: at its own event sub-step, then a line search over that sub-step.

    In each direction the step doubles while the objective improves (up to MAX_STEP sub-steps),
    falls back to one sub-step after a miss, and stops after ``opts.patience`` misses in a row
    next to the best; while nothing has succeeded, it scans further out instead (steps of
    FAIL_STEP, 2 FAIL_STEP, ... past the best, ``opts.fail_patience`` of them). Every solve starts
    from the best program found so far. ``seen``: {sub-step:
    values found there by earlier searches}; finding one of them again, this search has joined an
    earlier one's path, and stops.
    """
    objective, lam = pool.objective, pool.lam
    n_seg = int(ep.config.max_frames) * int(ep.kp.substeps)
    values, programs = {}, {}

    def attempt(m, program, smooth) -> bool:
        """Solve with the event in sub-step m; True if that joined an earlier search."""
        found = solve_event(ep, m, objective, lam, opts, program, smooth)
        if not found:
            values[m] = math.inf
            return False
        key = pool.key(pool.add(found, f"ipopt/event in sub-step {m + 1}"))
        values[m], programs[m] = float(key.min()), found[int(np.argmin(key))]
        return any(abs(values[m] - v) <= 1e-7 * max(1.0, abs(v)) for v in seen.get(m, ()))

    best = int(pool.rep["segment"][i_start])
    stop = attempt(best, pool.programs[i_start], smooth or opts.smooth_all)
    for direction in (1, -1):
        misses, step, scan = 0, 1 if values[best] < FAILED else FAIL_STEP, False
        while not stop and values[best] < math.inf:
            failing = scan or values[best] >= FAILED
            m = best + direction * step
            if misses >= (opts.fail_patience if failing else opts.patience) or not 1 <= m < n_seg:
                break
            if len(values) >= MAX_SOLVES:
                break
            if m not in values:
                stop = attempt(m, programs[best], opts.smooth_all or scan)
            if values[m] < values[best] - (FAIL_GAIN if values[best] >= FAILED else 1e-9):
                best, misses, scan = m, 0, False
                step = FAIL_STEP if values[m] >= FAILED else 1 if failing else min(2 * step, MAX_STEP)
            elif step > 1 and not failing:
                step = 1
            else:
                # the shortest time lies at the edge of success: past a failure there, scan further out
                scan = scan or (objective == "time" and values[m] >= FAILED)
                misses = 0 if scan and not failing else misses + 1
                step = (misses + 1) * (FAIL_STEP if scan or failing else 1)
    for m, v in values.items():
        seen.setdefault(m, []).append(v)


def solve_episode(
    spec: EpisodeSpec,
    objective: str = "min_speed",
    lam: float = 0.0,
    opts: OracleOptions = DEFAULT_OPTIONS,
    warm=(),
) -> dict:
    """The best program found for one episode, and its replayed outcome (a row of oracle.json)."""
    check_objective(objective, lam)
    casadi()  # the one-line error for a missing extra, before any work
    t0, c0 = time.perf_counter(), time.process_time()
    ep = setup_episode(spec)
    check_rate_limit(ep.config, opts)
    n_max = int(ep.config.max_frames)
    rate = opts.max_alpha_rate_radps
    pool = ProgramPool(spec, n_max, objective, lam, None if rate is None else rate * ep.config.frame_dt_s)
    pool.add(list(warm_programs(ep, opts.n_random, 0 if spec.seed is None else int(spec.seed))), "warm")
    given = [np.asarray(w, dtype=np.float64) for w in warm if len(w)]
    if given:
        pool.add(given, "warm start given")
    row = search_pool(pool, ep, spec, opts, objective, lam)
    row["solve_s"], row["solve_cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    return row


def search_pool(pool, ep, spec: EpisodeSpec, opts: OracleOptions, objective: str, lam: float) -> dict:
    """Search from the pool's best starts (smoothed and not, as ``opts`` says) and return the row of
    the best program found: the search loop of :func:`solve_episode`, shared with solves whose pool
    ranks candidates differently (the flight comparison's touchdown-speed window)."""
    seen: dict = {}
    for rank, i in enumerate(pool.starts(opts.n_starts)):
        for smooth in (True, False) if opts.both_starts else (opts.smooth_start and rank == 0,):
            _search(pool, ep, i, opts, seen, smooth)
    best = pool.best()
    return _row(spec, pool.rep, best, pool.programs[best], pool.methods[best], objective, lam)


def _row(spec, rep, i, program, method, objective, lam) -> dict:
    frames = int(rep["frames"][i]) or len(program)
    success = bool(rep["success"][i])
    value = float(objective_values(rep, objective, lam)[i])
    return {
        "seed": spec.seed,
        "success": success,
        "outcome": str(rep["outcome"][i]),
        "touchdown_speed_mps": float(rep["speed_mps"][i]),
        "miss_m": float(rep["miss_m"][i]),
        "touchdown_time_s": float(rep["time_s"][i]),
        "stall_distance_m": float(rep["stall_distance_m"][i]),
        "stall_time_s": float(rep["stall_time_s"][i]),
        "objective_value": value if success else None,
        "found": "best found" if success else "none found",
        "method": method,
        "solve_s": 0.0,
        "solve_cpu_s": 0.0,
        "alpha_program": [float(a) for a in program[:frames]],
    }
