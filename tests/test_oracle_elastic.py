"""The oracle's elastic NLPs: the path, event and region rows relaxed by penalised slacks."""

import numpy as np
import pytest

pytest.importorskip("casadi")

from gull_env.control.oracle import DEFAULT_OPTIONS, OracleOptions  # noqa: E402
from gull_env.control.oracle_episode import EpisodeSpec, setup_episode  # noqa: E402
from gull_env.control.oracle_nlp import ELASTIC_ROWS, NLPSettings  # noqa: E402
from gull_env.control.oracle_solve import (  # noqa: E402
    SLACK_TOL,
    _bounds,
    _pieces,
    _rollout,
    _solve,
    _stage_alphas,
    nlp_for,
)

#: a short approach to the v1 top (the event about 24 frames, 48 sub-steps, after the start)
SHORT = EpisodeSpec("GullLanding-v1", {}, None, {"state": (3.2, 1.4, 5.0, -0.6)})


@pytest.fixture(scope="module")
def short_episode():
    return setup_episode(SHORT)


def _solve_at(ep, m: int, elastic: bool):
    """(nlp, solution, Ipopt's status) of the exact min-speed solve with the event in sub-step m,
    started from the glide at pi/8 (its pieces those of the glide)."""
    nlp = nlp_for(ep, m, "min_speed", True, NLPSettings.of(OracleOptions(elastic=elastic)))
    glide = np.full(ep.config.max_frames, float(np.float32(np.pi / 8)))
    x = _rollout(ep, nlp, glide, True, 0.03)
    modes, lo, hi = _pieces(ep.kp, _stage_alphas(ep, nlp, np.concatenate([x, np.zeros(nlp.n_slack)])))
    p = nlp.params(ep.start, ep.wind, ep.buoy, 0.0, modes, m)
    sol = _solve(nlp, x, p, _bounds(ep, nlp, m, lo, hi))
    return nlp, sol, nlp.solver.stats()["return_status"]


def test_elastic_is_an_option_and_its_layout_holds_the_slacks(short_episode):
    assert not DEFAULT_OPTIONS.elastic and NLPSettings.of(OracleOptions(elastic=True)).elastic
    nlp, sol, _ = _solve_at(short_episode, 40, True)
    n = nlp.n_frames
    assert nlp.n_slack == len(ELASTIC_ROWS) and set(ELASTIC_ROWS) <= set(nlp.n_rows)
    lbx, ubx, lbg, ubg = _bounds(short_episode, nlp, 40)
    assert lbx.size == ubx.size == nlp.solver.size1_in(0) == nlp.n_state * (n + 1) + n + nlp.n_slack
    assert nlp.split(sol[0])[1].size == n and nlp.slack(sol[0]).size == len(ELASTIC_ROWS)
    # the region rows hold before the event's frame (20) and are off after it
    bx = np.arange(nlp.n_rows["box"].start, nlp.n_rows["box"].stop)[:n]
    assert np.isfinite(ubg[bx[:20]]).all() and np.isinf(ubg[bx[20:]]).all()


def test_where_the_event_can_happen_the_elastic_solve_is_the_hard_one(short_episode):
    hard, h, h_status = _solve_at(short_episode, 40, False)
    soft, s, s_status = _solve_at(short_episode, 40, True)
    assert h_status == s_status == "Solve_Succeeded" and h[3] and s[3]
    assert np.all(soft.slack(s[0]) <= SLACK_TOL)
    assert s[2] == pytest.approx(h[2], rel=1e-6)  # the penalty is exact: the same optimum
    assert np.abs(soft.split(s[0])[1] - hard.split(h[0])[1]).max() < 1e-4


def test_where_no_event_can_happen_the_elastic_solve_converges_and_is_not_taken_as_feasible(short_episode):
    # the event 3 sub-steps after the start: the top is 1.6 m away
    _, h, h_status = _solve_at(short_episode, 3, False)
    soft, s, s_status = _solve_at(short_episode, 3, True)
    assert h_status == "Infeasible_Problem_Detected" and not h[3]
    assert s_status == "Solve_Succeeded"  # no restoration phase: it converges, with a slack
    assert soft.slack(s[0]).max() > 1.0 and not s[3]


def test_gull_oracle_elastic_records_the_option_and_lands_the_short_approach(tmp_path):
    import json

    from gull_env.cli import main

    yml = tmp_path / "short.yml"
    yml.write_text(
        "env_id: GullLanding-v1\nseed: 0\nepisodes: 1\nreset_options:\n  state: [3.2, 1.4, 5.0, -0.6]\n"
    )
    out = tmp_path / "o"
    argv = ["oracle", "--env-id", "GullLanding-v1", "--scenario-file", str(yml), "--episodes", "1"]
    assert main([*argv, "--elastic", "--workers", "1", "--out", str(out)]) == 0
    data = json.loads((out / "oracle.json").read_text())
    assert data["options"]["elastic"] is True and data["episodes"][0]["success"]
