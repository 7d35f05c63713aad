"""The causal MPC: it sees no future wind, lands the nominal episode, its episode files replay, and
the gap decomposition's arithmetic."""

import json
import math

import numpy as np
import pytest

import gull_env  # noqa: F401  (registers the envs)
from agents.evaluate.episodes import run_episodes
from agents.evaluate.gap import gap_rows
from agents.evaluate.mpc_runs import MPC_VARIANTS, MPCRunner, merge_runs
from gull_env.cli import main
from gull_env.envs.landing_env_v1 import GullLandingV1Env
from gull_env.envs.policies import make_policy
from gull_env.envs.scenarios import resolve_scenario

pytest.importorskip("casadi")

from gull_env.control.mpc import (
    RANDOM_KWARGS,
    MPCController,
    MPCOptions,
    MPCPolicy,
    model_kwargs,
    wind_estimate,
)  # noqa: E402

V1 = "GullLanding-v1"


# ---- the wind estimate and the model ------------------------------------------------------------
def test_wind_estimate_recovers_a_planted_steady_wind():
    planted = np.array([-1.2, 0.3])
    env = GullLandingV1Env(wind_mps=tuple(planted))
    obs, _ = env.reset(options={"nominal": True})
    for _ in range(10):
        np.testing.assert_allclose(wind_estimate(obs), planted, atol=2e-5)  # float32 observations
        obs, *_ = env.step(np.array([0.3], np.float32))
    still = GullLandingV1Env()
    obs, _ = still.reset(options={"nominal": True})
    assert np.abs(wind_estimate(obs)).max() < 2e-5


def test_model_kwargs_drop_the_episode_draws_and_apply_the_model_error():
    sc = resolve_scenario("windy", V1)
    cfg = GullLandingV1Env.config_class(**sc.kwargs())
    m = model_kwargs(sc.kwargs(), cfg, MPCOptions(coef_scale=1.1, mass_scale=0.95))
    assert not set(m) & set(RANDOM_KWARGS)
    assert m["cl_max"] == pytest.approx(1.1 * cfg.cl_max) and m["cd_max"] == pytest.approx(1.1 * cfg.cd_max)
    assert m["params"].mass_kg == pytest.approx(0.95 * cfg.params.mass_kg)
    # the mass enters only through k = rho S / (2 M): +5 % mass is k / 1.05
    heavy = GullLandingV1Env.config_class(**model_kwargs({}, cfg, MPCOptions(mass_scale=1.05)))
    assert heavy.params.k_per_m == pytest.approx(cfg.params.k_per_m / 1.05, rel=1e-12)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("replan_every", 0),
        ("replan_every", 1.5),
        ("horizon_frames", 0),
        ("wind_model", "gusty"),
        ("coef_scale", 0.0),
    ],
)
def test_mpc_options_are_checked_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        MPCOptions(**{field: value})


def test_the_mpc_refuses_envs_it_cannot_control():
    with pytest.raises(ValueError, match="GullLanding-v1"):
        MPCController({}, env_id="GullLanding-v0")
    with pytest.raises(ValueError, match="observe_airflow"):
        MPCController({"observe_airflow": False})
    with pytest.raises(ValueError, match="action_mode"):
        MPCController({"action_mode": "alpha_rate"})


def test_gull_evaluate_names_a_bad_mpc_flag_and_refuses_mpc_on_v0(tmp_path, capsys):
    base = [
        "evaluate",
        "--env-id",
        V1,
        "--policies",
        "mpc",
        "--scenarios",
        "nominal",
        "--out",
        str(tmp_path / "o"),
    ]
    assert main([*base, "--mpc-replan-every", "0"]) == 2
    assert "--mpc-replan-every" in capsys.readouterr().err
    assert main([*base, "--mpc-wind-filter-s", "nan"]) == 2
    assert "--mpc-wind-filter-s" in capsys.readouterr().err
    v0 = ["evaluate", "--env-id", "GullLanding-v0", "--policies", "mpc", "--out", str(tmp_path / "p")]
    assert main(v0) == 2
    err = capsys.readouterr().err
    assert "--policies" in err and "GullLanding-v1" in err and len(err.strip().splitlines()) == 1


# ---- episodes as jobs -----------------------------------------------------------------------------
def test_one_episode_jobs_are_the_rows_of_the_batched_run():
    sc = resolve_scenario("windy", V1)
    flare = make_policy("flare", env_id=V1)
    batch = run_episodes(flare, sc, 5, record=False)
    jobs = merge_runs(
        [{**run_episodes(flare, sc, 1, seed=sc.seed + k, record=False), "mpc_timing": []} for k in range(5)]
    )
    assert jobs["seeds"] == batch["seeds"]
    for key in ("outcome", "success", "speed_mps", "miss_distance_m", "time_s", "return"):
        np.testing.assert_array_equal(jobs[key], batch[key])
    for a, b in zip(jobs["alpha_programs"], batch["alpha_programs"], strict=True):
        np.testing.assert_array_equal(a, b)


# ---- causality, landing, replay -----------------------------------------------------------------
def _fly(env_kwargs, frames=None):
    """(commands, observations) of the MPC flying the nominal start of an env with ``env_kwargs``."""
    env = GullLandingV1Env(**env_kwargs)
    c = MPCController(env_kwargs, MPCOptions(replan_every=2))
    obs, _ = env.reset(options={"nominal": True})
    commands, seen = [], [obs.copy()]
    for _ in range(frames or env.config.max_frames):
        commands.append(np.float32(c.act(obs)))
        obs, _, term, trunc, info = env.step(np.array([commands[-1]], np.float32))
        seen.append(obs.copy())
        if term or trunc:
            break
    return np.array(commands), np.array(seen), info


@pytest.mark.slow
def test_perturbing_the_wind_after_frame_k_leaves_the_commands_up_to_k_unchanged():
    """A gust that begins in frame k (its wind is sampled at the frame's start) reaches the
    observation at k + 1: commands 0..k must be the same, and later ones may react."""
    k = 20
    dt = GullLandingV1Env().config.frame_dt_s
    calm, calm_obs, _ = _fly({}, frames=40)
    gust = {"gust_mps": 1.0, "gust_start_s": (k - 0.5) * dt, "gust_length_s": 0.4}
    gusty, gusty_obs, _ = _fly(gust, frames=40)
    np.testing.assert_array_equal(calm_obs[: k + 1], gusty_obs[: k + 1])  # the episode's past is the same
    assert not np.array_equal(calm_obs[k + 1], gusty_obs[k + 1])  # and the gust is felt at k + 1
    np.testing.assert_array_equal(gusty[: k + 1], calm[: k + 1])
    assert not np.array_equal(gusty[k + 1 :], calm[k + 1 :])  # it re-plans on what it sensed


@pytest.mark.slow
def test_with_no_wind_and_the_true_model_it_lands_the_nominal_episode():
    commands, _, info = _fly({})
    assert info["outcome"] == "perched" and info["touchdown"]["success"]
    with open("data/oracle-v1/nominal/oracle.json", encoding="utf-8") as f:
        oracle = json.load(f)["episodes"][0]
    # the nominal plan is the oracle's problem in the model; flown closed loop it keeps its speed
    assert abs(info["touchdown"]["speed_mps"] - oracle["touchdown_speed_mps"]) < 0.01


@pytest.mark.slow
def test_a_wrong_model_flies_another_episode_than_the_true_one():
    """Positive control of the model-error rows: the coefficient error reaches the commands."""
    true, _, _ = _fly({}, frames=12)
    wrong_env = GullLandingV1Env()
    c = MPCController({}, MPCOptions(replan_every=2, coef_scale=1.1))
    obs, _ = wrong_env.reset(options={"nominal": True})
    wrong = []
    for _ in range(12):
        wrong.append(np.float32(c.act(obs)))
        obs, *_ = wrong_env.step(np.array([wrong[-1]], np.float32))
    assert np.max(np.abs(np.array(wrong) - true)) > 1e-3


@pytest.mark.slow
def test_mpc_episode_files_replay_and_record_the_compute(tmp_path):
    from gull_env.control.oracle_episode import EpisodeSpec, replay

    out = tmp_path / "ev"
    rc = main(
        ["evaluate", "--env-id", V1, "--policies", "mpc", "--scenarios", "windy", "--episodes", "2"]
        + ["--workers", "2", "--out", str(out), "--no-progress"]
    )
    assert rc == 0
    ev = json.loads((out / "evaluation.json").read_text())
    compute = ev["mpc"]["windy"]["mpc"]["compute"]
    assert compute["frames"] > 0 and compute["cpu_ms_per_frame"] > 0
    sc = resolve_scenario("windy", V1)
    eps = json.loads((out / "episodes" / "mpc.windy.json").read_text())["episodes"]
    assert [e["seed"] for e in eps] == [sc.seed, sc.seed + 1]
    for e in eps:
        again = replay(EpisodeSpec(V1, sc.kwargs(), e["seed"], sc.options()), np.array(e["alpha_program"]))
        assert again["outcome"][0] == e["outcome"]
        assert again["speed_mps"][0] == pytest.approx(e["touchdown_speed_mps"], abs=1e-8)


@pytest.mark.slow
def test_mpc_runs_on_a_dask_scheduler_as_in_processes():
    pytest.importorskip("distributed")
    sc = resolve_scenario("randomized", V1)
    local = MPCRunner("mpc", MPCOptions(replan_every=6), workers=1).run(sc, 1, False)
    dask = MPCRunner("mpc", MPCOptions(replan_every=6), scheduler="local:1").run(sc, 1, False)
    np.testing.assert_array_equal(local["alpha_programs"][0], dask["alpha_programs"][0])
    assert local["outcome"][0] == dask["outcome"][0]


class _Counting:
    """A stand-in controller that counts its frames and resets."""

    def __init__(self):
        self.frame, self.resets = 0, 0

    def reset(self):
        self.frame, self.resets = 0, self.resets + 1

    def act(self, obs):
        self.frame += 1
        return 0.0


def test_a_policy_row_resets_its_controller_at_episode_start_and_when_the_time_left_grows():
    p = MPCPolicy()
    p.controllers = [_Counting(), _Counting()]
    obs = np.zeros((2, 8))
    obs[:, 5] = [3.0, 3.0]
    p.predict(obs, episode_start=np.array([True, True]))  # fresh controllers: nothing to reset
    obs[:, 5] = [2.9, 2.9]
    p.predict(obs, episode_start=np.array([False, False]))
    assert [c.resets for c in p.controllers] == [0, 0]
    obs[:, 5] = [2.8, 3.0]  # row 1 was autoreset: its time left grew
    p.predict(obs, episode_start=np.array([False, False]))
    assert [c.resets for c in p.controllers] == [0, 1]
    p.predict(obs, episode_start=np.array([True, False]))
    assert [c.resets for c in p.controllers] == [1, 1]


# ---- the decomposition ------------------------------------------------------------------------------
def _metrics(success, n=100, vs_oracle=None, vs_mpc=None):
    return {
        "n_episodes": n,
        "success_rate": success,
        "success_ci95": [success - 0.05, min(success + 0.05, 1.0)],
        "vs_oracle": {"speed_regret_median_mps": vs_oracle, "n_both_success": 90},
        "vs_mpc": None if vs_mpc is None else {"speed_regret_median_mps": vs_mpc, "n_both_success": 90},
    }


def test_gap_rows_split_a_planted_gap_into_its_shares():
    merged = {
        "mpc": {"w": _metrics(0.94, vs_oracle=0.01)},
        "mpc-coef+10": {"w": _metrics(0.90, vs_oracle=0.05, vs_mpc=0.04)},
        "ppo": {"w": _metrics(0.91, vs_oracle=0.16, vs_mpc=0.15)},
    }
    oracle = {"n_episodes": 100, "success_rate": 0.96, "success_ci95": [0.9, 0.99]}
    seeds = {"ppo": {"iqm": {"w": {"success_rate": {"iqm": 0.89, "ci95": [0.8, 0.92], "n_seeds": 5}}}}}
    g = gap_rows("w", merged, oracle, seeds)
    s = g["shares"]
    assert s["foresight_points"] == pytest.approx(2.0)
    assert s["model_points[mpc-coef+10]"] == pytest.approx(4.0)
    assert s["learning_points[ppo]"] == pytest.approx(3.0)
    assert s["learning_points[ppo (IQM)]"] == pytest.approx(5.0)
    assert s["learning_regret_median_mps[ppo]"] == 0.15
    assert [r["row"] for r in g["rows"]] == ["oracle", "mpc", "mpc-coef+10", "ppo", "ppo (IQM)"]
    assert gap_rows("w", {"ppo": merged["ppo"]}, oracle, seeds) is None  # no reference MPC: no gap
    assert gap_rows("w", merged, None, seeds) is None


def test_every_variant_changes_one_thing_of_the_true_model():
    base = MPCOptions()
    for name, change in MPC_VARIANTS.items():
        opts = MPCRunner(name).opts
        differs = {
            f for f in ("coef_scale", "mass_scale", "wind_model") if getattr(opts, f) != getattr(base, f)
        }
        assert differs == set(change), name
    assert math.isclose(MPCRunner("mpc-coef-10").opts.coef_scale, 0.9)


def test_the_wind_forecasts_hold_filter_and_ignore_the_estimates():
    steps = [np.array([1.0, 0.0])] + [np.array([0.0, 0.0])] * 5
    hold, filt, still = (MPCController({}, MPCOptions(wind_model=w)) for w in ("hold", "filter", "still"))
    got = {c.opts.wind_model: [c._forecast(w).copy() for w in steps] for c in (hold, filt, still)}
    np.testing.assert_array_equal(got["hold"][-1], [0.0, 0.0])
    a = 1.0 - math.exp(-hold.dt / 0.1)  # the filter's gain per frame
    np.testing.assert_allclose(got["filter"][-1], [(1.0 - a) ** 5, 0.0])
    assert all(not f.any() for f in got["still"])


def test_the_horizon_limits_the_frames_a_plan_may_take():
    c = MPCController({}, MPCOptions(horizon_frames=7))
    spec, ep = c._episode(np.array([0.0, 3.0, 5.0, -0.2, 0.3]), np.zeros(2))
    assert ep.config.max_frames == 7 and ep.wind.shape == (7, 2)
    c.frame = c.max_frames - 3  # near the time limit: what is left
    assert c._episode(np.array([0.0, 3.0, 5.0, -0.2, 0.3]), np.zeros(2))[1].config.max_frames == 3
