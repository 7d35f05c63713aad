"""One event segment of the oracle's search: Ipopt solves on exact linear pieces, switched where they bind.

The paper's C_l, C_d are piecewise linear in alpha. A solve fixes every stage's linear piece (a
smooth NLP, exact on it, the stage alpha bounded to its piece); a piece edge that binds with a
multiplier pushing outwards moves that stage into the next piece and the solve is repeated from
its answer, until nothing moves, nothing improves, or ``mode_rounds`` solves. A stage pushed back
to an edge it came across sits on a kink both pieces push it to, and stays there. Optionally the
first solve is of the smoothed model (corners of ``eps_rad``), which explores across the pieces.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .oracle_episode import Episode
from .oracle_model import casadi, frame_functions, held, piece_table
from .oracle_nlp import ELASTIC_ROWS, ELASTIC_UNIT, WINDOW_FRAMES, NLPSettings, nlp_of

__all__ = ["solve_event", "nlp_for"]


def nlp_for(ep: Episode, m: int, objective: str, exact: bool, settings: NLPSettings):
    """The built NLP (cached in the process) that serves event segment ``m``.

    Its size depends on ``m`` only, so that every answer is the same whatever was solved before in
    the process: the events in WINDOW_FRAMES consecutive frames share one NLP (the frames after
    the event are flown on, unconstrained).
    """
    frames = m // int(ep.kp.substeps) + 1
    n = WINDOW_FRAMES * math.ceil(frames / WINDOW_FRAMES)
    return nlp_of(ep.kp, min(n, int(ep.config.max_frames)), objective, exact, settings)


@functools.lru_cache(maxsize=8)
def _edges(kp):
    return piece_table(kp)


def _pieces(kp, alphas: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(modes (4, stages), lower, upper bounds of every stage's alpha) of the linear piece it lies on."""
    edges, cl, cd = _edges(kp)
    j = np.clip(np.searchsorted(edges, alphas, side="right") - 1, 0, edges.size - 2)
    lo, hi = edges[j], edges[j + 1]
    c1, d1 = (cl[j + 1] - cl[j]) / (hi - lo), (cd[j + 1] - cd[j]) / (hi - lo)
    return np.array([cl[j] - c1 * lo, c1, cd[j] - d1 * lo, d1]), lo, hi


def _commands(ep: Episode, program: np.ndarray, n: int) -> np.ndarray:
    """``program`` as ``n`` commands (the last held), clipped to the action range."""
    u = np.concatenate([program[:n], np.full(max(n - program.size, 0), program[-1])])
    return np.clip(u, ep.kp.action_low, ep.kp.action_high)


@functools.lru_cache(maxsize=64)
def _held_flight(kp, eps: float, exact: bool, n: int):
    """Function (start (4,), commands (1, n), wind (2, n), pieces (4, n)) -> the n frame-end states
    (4, n): the held-alpha frame function, accumulated over n frames in one call."""
    ca = casadi()
    frame = frame_functions(kp, eps)[1 if exact else 0]
    s, u, w, m = ca.SX.sym("s", 4), ca.SX.sym("u"), ca.SX.sym("w", 2), ca.SX.sym("m", 4, 1)
    return ca.Function("held_frame", [s, u, w, m], [frame(s, 0.0, u, w, m)[0]]).mapaccum(n)


def _held_rollout(ep: Episode, u: np.ndarray, exact: bool, eps: float) -> np.ndarray:
    """_rollout's states (n + 1, 4) when alpha is the held command (its pieces known in advance)."""
    n = u.size
    modes = _pieces(ep.kp, u)[0] if exact else np.zeros((4, n))
    ends = np.asarray(_held_flight(ep.kp, eps, exact, n)(ep.start[:4], u[None], ep.wind[:n].T, modes))
    states = np.concatenate([ep.start[None, :4], ends.T])
    bad = np.flatnonzero(~np.all(np.isfinite(states), axis=1))
    if bad.size:  # held at the last finite state, as the frame-by-frame loop does
        states[bad[0] :] = states[bad[0] - 1]
    return states


def _rollout(ep: Episode, nlp, program: np.ndarray, exact: bool, eps: float) -> np.ndarray:
    """The solver's starting point: the program flown by the NLP's own frame function (states, commands)."""
    smooth, exact_frame = frame_functions(ep.kp, eps)
    n, ns = nlp.n_frames, nlp.n_state
    u = _commands(ep, program, n)
    if held(ep.kp):
        return np.concatenate([_held_rollout(ep, u, exact, eps).ravel(), u])
    s, a = ep.start[:4].copy(), float(ep.start[4])  # frame by frame: the pieces follow the wing angle
    states = np.empty((n + 1, ns))
    zero = np.zeros((4, nlp.n_stages))
    for k in range(n + 1):
        states[k] = np.append(s, a)[:ns]
        if k == n:
            break
        if exact:  # the pieces of this frame's stage alphas (which do not depend on the coefficients)
            alphas = np.asarray(smooth(s, a, u[k], ep.wind[k], zero)[3]).ravel()
            out = exact_frame(s, a, u[k], ep.wind[k], _pieces(ep.kp, alphas)[0])
        else:
            out = smooth(s, a, u[k], ep.wind[k], zero)
        s, a = np.asarray(out[0]).ravel(), float(out[1])
        if not np.all(np.isfinite(s)):
            states[k + 1 :] = states[k]
            break
    return np.concatenate([states.ravel(), u])


def _stage_alphas(ep: Episode, nlp, xopt: np.ndarray) -> np.ndarray:
    """Alpha at every coefficient stage of the solution (n_stages per frame)."""
    X, U = nlp.split(xopt)
    if held(ep.kp):
        return U.copy()
    frame = frame_functions(ep.kp, 0.01)[0]
    modes = np.zeros((4, nlp.n_stages))
    return np.concatenate(
        [
            np.asarray(frame(X[:4, k], X[4, k], U[k], ep.wind[k], modes)[3]).ravel()
            for k in range(nlp.n_frames)
        ]
    )


def _bounds(ep: Episode, nlp, m: int, lo=None, hi=None):
    if held(ep.kp):  # the stage alpha is the command: its piece bounds the variable
        return nlp.bounds(ep.buoy, m, u_lo=lo, u_hi=hi)
    return nlp.bounds(ep.buoy, m, alpha_lo=lo, alpha_hi=hi)


#: an elastic solve holds the relaxed rows (every slack at most this) or counts as infeasible
SLACK_TOL = 1e-6


def _with_slacks(nlp, x_init: np.ndarray, p: np.ndarray, lbg, ubg) -> np.ndarray:
    """``x_init`` (states and commands, any slacks dropped) with each elastic slack set to the
    largest violation of its rows there (in ELASTIC_UNIT), so that the start holds every row."""
    if not nlp.n_slack:
        return x_init
    core = nlp.n_state * (nlp.n_frames + 1) + nlp.n_frames
    x = np.concatenate([x_init[:core], np.zeros(nlp.n_slack)])
    g = np.asarray(nlp.solver.get_function("nlp_g")(x, p)).ravel()
    with np.errstate(invalid="ignore"):
        v = np.nan_to_num(np.maximum(lbg - g, 0.0) + np.maximum(g - ubg, 0.0), nan=0.0, posinf=0.0)
    for i, name in enumerate(ELASTIC_ROWS):
        part = v[nlp.n_rows[name]]
        x[core + i] = (part.max() if part.size else 0.0) / ELASTIC_UNIT + 1e-3
    return x


def _solve(nlp, x_init: np.ndarray, p: np.ndarray, bounds):
    """(x, multipliers of the stage alphas, objective, converged) of one Ipopt solve, or None.

    ``converged``: Ipopt succeeded and, on an elastic NLP, every slack is at most SLACK_TOL (else
    the rows cannot all hold at this event sub-step, as a hard NLP's infeasible end says).
    """
    lbx, ubx, lbg, ubg = bounds
    x_init = _with_slacks(nlp, x_init, p, lbg, ubg)
    try:
        sol = nlp.solver(x0=np.clip(x_init, lbx, ubx), p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    except RuntimeError:  # an evaluation error inside Ipopt: no answer from this start
        return None
    x = np.asarray(sol["x"]).ravel()
    if not np.all(np.isfinite(x)):
        return None
    if "alpha" in nlp.n_rows:
        mult = np.asarray(sol["lam_g"]).ravel()[nlp.n_rows["alpha"]]
    else:
        first = nlp.n_state * (nlp.n_frames + 1)
        mult = np.asarray(sol["lam_x"]).ravel()[first : first + nlp.n_frames]
    feasible = bool(np.all(nlp.slack(x) <= SLACK_TOL))
    return x, mult, float(sol["f"]), bool(nlp.solver.stats()["success"]) and feasible


def _switch(kp, alphas: np.ndarray, lam: np.ndarray, crossed: set, tol: float = 1e-6):
    """Stage alphas moved into the neighbouring piece where a piece's edge binds, or None (no change).

    A stage crosses each edge once (``crossed``: (stage, edge) pairs, updated): pushed back to an
    edge it came across, it sits on a kink that both pieces push it to, and stays there.
    """
    edges = _edges(kp)[0]
    j = np.clip(np.searchsorted(edges, alphas, side="right") - 1, 0, edges.size - 2)
    up = (lam > tol) & (np.abs(alphas - edges[j + 1]) < 1e-5) & (j + 1 < edges.size - 1)
    down = (lam < -tol) & (np.abs(alphas - edges[j]) < 1e-5) & (j > 0)
    edge = np.where(up, j + 1, j)
    for i in np.flatnonzero(up | down):
        if (i, edge[i]) in crossed:
            up[i] = down[i] = False
        else:
            crossed.add((i, edge[i]))
    if not (up.any() or down.any()):
        return None
    out = alphas.copy()
    out[up] = edges[j[up] + 1] + 1e-7  # inside the piece above
    out[down] = edges[j[down]] - 1e-7
    return out


def solve_event(
    ep: Episode, m: int, objective: str, lam: float, opts, program: np.ndarray, smooth: bool
) -> list[np.ndarray]:
    """Programs (one per solve) from ``program`` with the event in segment ``m`` (``opts``: OracleOptions).

    ``smooth``: the first solve is of the smoothed model, its answer's pieces the exact solves' start;
    then at most ``opts.mode_rounds`` solves on the exact pieces. Without kinks (the flat plate) one
    solve of the analytic model.
    """
    settings = NLPSettings.of(opts)
    kinks = _edges(ep.kp)[0].size > 2
    nlp = nlp_for(ep, m, objective, kinks, settings)
    found = []
    x = None
    if smooth and kinks:
        rough = nlp_for(ep, m, objective, False, settings)
        zero = np.zeros((4, rough.n_stages * rough.n_frames))
        p = rough.params(ep.start, ep.wind, ep.buoy, lam, zero, m)
        sol = _solve(rough, _rollout(ep, rough, program, False, opts.eps_rad), p, _bounds(ep, rough, m))
        if sol is not None:
            found.append(rough.split(sol[0])[1])
            program = found[-1]
            x = sol[0] if rough.n_frames == nlp.n_frames else None
    if x is None:
        x = _rollout(ep, nlp, program, kinks, opts.eps_rad)
    alphas, crossed, f_last = _stage_alphas(ep, nlp, x), set(), math.inf
    for _ in range(opts.mode_rounds if kinks else 1):
        modes, lo, hi = _pieces(ep.kp, alphas)
        p = nlp.params(ep.start, ep.wind, ep.buoy, lam, modes if kinks else 0 * modes, m)
        sol = _solve(nlp, x, p, _bounds(ep, nlp, m, lo, hi) if kinks else _bounds(ep, nlp, m))
        if sol is None:
            break
        x, f = sol[0], sol[2]
        found.append(nlp.split(x)[1])
        if not kinks or not sol[3] or f > f_last - 1e-7 * abs(f_last):  # infeasible, or no gain
            break
        f_last = f
        alphas = _switch(ep.kp, _stage_alphas(ep, nlp, x), sol[1], crossed)
        if alphas is None:
            break
    return found
