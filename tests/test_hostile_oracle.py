"""Hostile inputs to `gull oracle` and `gull evaluate --oracle` (issue 38: items 3, 5, 7, 8, 9, 12, 13).

Bad arguments, warm-start files and scenarios are refused before any solve, in one line through
`gull`'s main (exit 2, ``--debug`` re-raises); an oracle.json records its scenario's content, and
one of other episodes or with out-of-range values is refused by ``--oracle``; every returned
program respects ``--max-alpha-rate``. Only the last test solves an NLP (slow).
"""

import json
import math
import os
import threading

import numpy as np
import pytest

import gull_env  # noqa: F401  (registers the envs)
from agents.evaluate.oracle_compare import load_oracle, oracles_for
from gull_env.cli import main
from gull_env.control import oracle_run
from gull_env.control.oracle import OracleOptions, ProgramPool, limit_rate
from gull_env.control.oracle_episode import ENV_CLASSES, EpisodeSpec
from gull_env.control.oracle_run import (
    MAX_EPISODES,
    ScenarioData,
    check_warm_starts,
    episode_specs,
    load_warm_starts,
    run_oracle,
    scenario_record,
)
from gull_env.envs.scenarios import select_scenarios

pytest.importorskip("casadi")

V1 = "GullLanding-v1"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RANDOMIZED_SEED = 10000  # GullLanding-v1's built-in randomized scenario


def _gull(capsys, *args):
    """(exit code, stderr) of `gull oracle ARGS`."""
    code = main(["oracle", *args])
    return code, capsys.readouterr().err


def _within(fn, seconds=20):
    """``fn()``'s result, or a failure if it takes longer than ``seconds`` (a hang, on a daemon thread)."""
    done = {}

    def run():
        try:
            done["result"] = fn()
        except BaseException as exc:  # handed to the test's thread
            done["error"] = exc

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(timeout=seconds)
    assert not worker.is_alive(), f"hung for more than {seconds} s"
    if "error" in done:
        raise done["error"]
    return done["result"]


def _no_solve(monkeypatch):
    """Make any solve fail the test: a refusal must come before the first one."""

    def solve(*a, **k):
        raise AssertionError("an episode was solved before the input was refused")

    monkeypatch.setattr(oracle_run, "solve_episode", solve)


def _fake_solve(monkeypatch, calls=None):
    """A solve that returns a made-up row at once (the NLP is not what these tests are about)."""

    def solve(spec, objective, lam, opts, warm):
        if calls is not None:
            calls.append(spec.seed)
        return {"seed": spec.seed, "success": True, "touchdown_speed_mps": 4.2, "alpha_program": [0.4]}

    monkeypatch.setattr(oracle_run, "solve_episode", solve)


# ---- item 8: arguments refused up front, through gull's main ------------------------------------
@pytest.mark.parametrize(
    "args, needle",
    [
        (["--episodes", "0"], "--episodes"),
        (["--episodes", "-3"], "--episodes"),
        (["--scenario", "randomized", "--episodes", "0"], "--episodes"),
        (["--scenario", "randomized", "--episodes", str(MAX_EPISODES + 1)], "--episodes"),
        (["--workers", "0"], "--workers"),
        (["--workers", "-2"], "--workers"),
        (["--max-alpha-rate", "-1"], "--max-alpha-rate"),
        (["--max-alpha-rate", "0"], "--max-alpha-rate"),
        (["--max-alpha-rate", "nan"], "--max-alpha-rate"),
        (["--max-alpha-rate", "inf"], "--max-alpha-rate"),
        (["--lambda", "nan", "--objective", "weighted"], "--lambda"),
    ],
)
def test_bad_arguments_are_one_line_errors_with_exit_2_before_any_solve(
    tmp_path, capsys, monkeypatch, args, needle
):
    _no_solve(monkeypatch)
    code, err = _gull(capsys, "--env-id", V1, *args, "--out", str(tmp_path / "o"))
    assert code == 2 and err.startswith("gull oracle: error: ") and needle in err
    assert err.count("\n") == 1 and not (tmp_path / "o").exists()


def test_debug_re_raises_an_oracle_error(tmp_path, monkeypatch):
    _no_solve(monkeypatch)
    with pytest.raises(ValueError, match="--episodes"):
        main(["--debug", "oracle", "--episodes", "0", "--out", str(tmp_path / "o")])


def test_the_api_refuses_a_bad_rate_limit_and_worker_count():
    for rate in (-1.0, 0.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="max_alpha_rate_radps"):
            OracleOptions(max_alpha_rate_radps=rate)
    sc = ScenarioData("s", V1, RANDOMIZED_SEED, 2, {"init_height_m": 0.2}, {})
    with pytest.raises(ValueError, match="workers"):
        run_oracle(sc, episodes=1, workers=-2, progress=False)
    with pytest.raises(ValueError, match="episodes"):
        run_oracle(sc, episodes=0, progress=False)


# ---- item 9: episode cap ------------------------------------------------------------------------
def test_a_scenario_of_1e12_episodes_is_refused_at_once(tmp_path, capsys, monkeypatch):
    _no_solve(monkeypatch)
    f = tmp_path / "huge.yml"
    f.write_text(f"env_id: {V1}\nseed: 10000\nepisodes: 1000000000000\nenv_kwargs: {{init_height_m: 0.2}}\n")
    args = ["--env-id", V1, "--scenario-file", str(f), "--out", str(tmp_path / "o")]
    code, err = _within(lambda: _gull(capsys, *args))
    assert code == 2 and "huge.yml" in err and "episodes" in err and err.count("\n") == 1


# ---- items 9, 12, 13: warm-start files -----------------------------------------------------------
def _warm_file(path, seeds):
    eps = [{"seed": s, "success": True, "alpha_program": [0.39, 0.4]} for s in seeds]
    path.write_text(
        json.dumps({"env_id": V1, "scenario": "randomized", "first_seed": seeds[0], "episodes": eps})
    )
    return path


def _warm_args(tmp_path, warm):
    args = ["--env-id", V1, "--scenario", "randomized", "--episodes", "2", "--workers", "1"]
    return args + ["--warm-start-from", str(warm), "--out", str(tmp_path / "o")]


def test_a_warm_start_that_is_a_device_or_a_fifo_is_refused_without_reading_it(tmp_path, capsys, monkeypatch):
    _no_solve(monkeypatch)
    fifo = tmp_path / "warm.fifo"
    os.mkfifo(fifo)
    for bad in ("/dev/zero", fifo):
        code, err = _within(lambda b=bad: _gull(capsys, *_warm_args(tmp_path, b)))
        assert code == 2 and str(bad) in err and "regular file" in err and err.count("\n") == 1


def test_a_truncated_warm_start_names_the_file(tmp_path, capsys, monkeypatch):
    _no_solve(monkeypatch)
    good = _warm_file(tmp_path / "full.json", [RANDOMIZED_SEED, RANDOMIZED_SEED + 1])
    cut = tmp_path / "cut.json"
    cut.write_text(good.read_text()[:-20])
    code, err = _gull(capsys, *_warm_args(tmp_path, cut))
    assert code == 2 and f"--warm-start-from {cut}" in err and "not valid JSON" in err


@pytest.mark.parametrize(
    "episode, field",
    [
        ({"seed": True, "alpha_program": [0.4]}, "seed"),
        ({"seed": [1], "alpha_program": [0.4]}, "seed"),
        ({"seed": 10000, "alpha_program": []}, "alpha_program"),
        ({"seed": 10000, "alpha_program": ["0.4"]}, "alpha_program"),
        ({"seed": 10000, "alpha_program": 0.4}, "alpha_program"),
    ],
)
def test_bad_warm_start_episodes_name_the_field(tmp_path, episode, field):
    f = tmp_path / "w.json"
    f.write_text(json.dumps({"episodes": [episode]}))
    with pytest.raises(ValueError, match=rf"w.json: episodes\[0\]\.{field}"):
        load_warm_starts(f)


def test_a_warm_start_of_other_episodes_is_refused(tmp_path, capsys, monkeypatch):
    _no_solve(monkeypatch)
    other = _warm_file(tmp_path / "other.json", [5, 6])
    code, err = _gull(capsys, *_warm_args(tmp_path, other))
    assert code == 2 and "other.json" in err and "none of its episodes" in err


def test_a_partly_matching_warm_start_warns_and_is_used(tmp_path, capsys, monkeypatch):
    calls = []
    _fake_solve(monkeypatch, calls)
    part = _warm_file(tmp_path / "part.json", [RANDOMIZED_SEED + 1, 7])
    code, err = _gull(capsys, *_warm_args(tmp_path, part))
    assert code == 0 and "gull oracle: warning: " in err and "part.json: 1 of its 2 seeds (seed 7)" in err
    assert calls == [RANDOMIZED_SEED, RANDOMIZED_SEED + 1]
    # the direct check: none matching is refused, all matching is silent
    specs = episode_specs(ScenarioData("s", V1, 100, 3, {}, {}), 3)
    with pytest.raises(ValueError, match="none of its episodes"):
        check_warm_starts({5: [np.zeros(2)]}, specs, "w.json")
    assert check_warm_starts({100: [np.zeros(2)], 102: [np.zeros(2)]}, specs, "w.json") is None


# ---- item 5: the scenario checked before any solve; failures name the scenario and the seed ------
def test_a_start_box_outside_the_env_is_refused_before_any_solve(tmp_path, capsys, monkeypatch):
    _no_solve(monkeypatch)
    f = tmp_path / "high.yml"
    f.write_text(f"env_id: {V1}\nseed: 10000\nepisodes: 40\nenv_kwargs: {{init_height_m: 1.6}}\n")
    code, err = _gull(capsys, "--env-id", V1, "--scenario-file", str(f), "--out", str(tmp_path / "o"))
    assert code == 2 and "high.yml" in err and "init_height_m" in err and err.count("\n") == 1


def test_a_start_refused_at_reset_names_the_scenario_and_the_seed(monkeypatch):
    """Whatever the env refuses only at reset (here: a made-up refusal of seed 10007) is found
    before any solve, by drawing every start."""
    _no_solve(monkeypatch)
    venv_class = ENV_CLASSES[V1]
    real = venv_class.reset

    def reset(self, *, seed=None, options=None):
        if seed is not None and 10007 in list(np.atleast_1d(seed)):
            raise ValueError("the start is below the water")
        return real(self, seed=seed, options=options)

    monkeypatch.setattr(venv_class, "reset", reset)
    sc = ScenarioData("high", V1, 10000, 40, {"init_height_m": 0.2}, {}, "high.yml")
    with pytest.raises(ValueError, match=r"scenario 'high' \(high.yml\): seed 10007: the start is below"):
        run_oracle(sc, episodes=40, workers=1, progress=False)


def test_a_failing_episode_names_the_scenario_and_the_seed(monkeypatch):
    def solve(spec, *args):
        if spec.seed == 10003:
            raise ValueError("the NLP's start is not finite")
        return {"seed": spec.seed, "success": True, "touchdown_speed_mps": 4.2}

    monkeypatch.setattr(oracle_run, "solve_episode", solve)
    sc = ScenarioData("s", V1, 10000, 6, {"init_height_m": 0.2}, {}, "s.yml")
    with pytest.raises(
        ValueError, match=r"scenario 's' \(s.yml\): seed 10003: the NLP's start is not finite"
    ):
        run_oracle(sc, episodes=6, workers=1, progress=False)


def test_a_rate_limit_on_an_env_of_rate_actions_is_refused_before_any_solve(monkeypatch):
    _no_solve(monkeypatch)
    sc = ScenarioData("r", V1, 0, 1, {"action_mode": "alpha_rate"}, {"nominal": True})
    with pytest.raises(ValueError, match="action_mode is 'alpha_rate'"):
        run_oracle(sc, episodes=1, opts=OracleOptions(max_alpha_rate_radps=2.0), progress=False)


# ---- item 7: every returned program respects --max-alpha-rate -------------------------------------
def test_limit_rate_holds_every_frame_to_the_step():
    rng = np.random.default_rng(0)
    prog = rng.uniform(-0.5, 1.8, 200)
    prog[50:60] = 1.8  # a step, as the glide-then-flare warm starts have
    out = limit_rate(prog, 0.03)
    assert np.max(np.abs(np.diff(out))) <= 0.03 * (1 + 1e-12) and out[0] == prog[0]
    assert out.min() >= prog.min() and out.max() <= prog.max()  # within the action range
    assert limit_rate(prog, None) is prog  # no limit: unchanged


def test_the_pool_holds_warm_starts_to_the_rate_limit():
    """Every program the search can return comes from its pool: a warm start that jumps (the
    winner of issue 38's 70.6 rad/s program) is held to the limit before it is replayed."""
    spec = EpisodeSpec(V1, {}, None, {"nominal": True})
    step = 2.0 / 59.94
    pool = ProgramPool(spec, 120, "min_speed", 0.0, step)
    jump = np.where(np.arange(120) < 40, math.pi / 8, 1.8)
    pool.add([jump, np.full(120, 0.3)], "warm")
    assert len(pool.programs) == 2
    for prog in pool.programs:
        assert np.max(np.abs(np.diff(prog))) <= step * (1 + 1e-9)
    free = ProgramPool(spec, 120, "min_speed", 0.0)  # no limit: the program is kept as given
    free.add([jump], "warm")
    assert np.array_equal(free.programs[0], jump)


@pytest.mark.slow
def test_the_returned_program_respects_the_rate_limit():
    from gull_env.control.oracle import solve_episode

    rate = 2.0
    spec = EpisodeSpec(V1, {}, None, {"state": (3.2, 1.4, 5.0, -0.6)})
    opts = OracleOptions(max_alpha_rate_radps=rate, n_random=2, n_starts=1, mode_rounds=2, patience=1)
    row = solve_episode(spec, "min_speed", opts=opts)
    dt = spec.venv(1).config.frame_dt_s
    prog = np.asarray(row["alpha_program"])
    assert prog.size > 1 and np.max(np.abs(np.diff(prog))) / dt <= rate * (1 + 1e-6)


# ---- item 3: oracle.json records its scenario; --oracle refuses other episodes ---------------------
def _evaluated(*names, files=()):
    return select_scenarios(list(names) if names else None, files, V1)


def _oracle_of(tmp_path, monkeypatch, sc, episodes=2, name="o"):
    _fake_solve(monkeypatch)
    r = run_oracle(sc, episodes=episodes, workers=1, progress=False)
    return oracle_run.write_oracle(r, tmp_path / name / sc.name)


def test_oracle_json_records_the_scenario_content(tmp_path, monkeypatch):
    sc = oracle_run.oracle_scenario("windy", V1, False)
    data = json.loads(_oracle_of(tmp_path, monkeypatch, sc).read_text())
    content = data["scenario_content"]
    assert content == scenario_record(sc)
    assert content["env_kwargs"]["wind_random_mps"] == sc.env_kwargs["wind_random_mps"]
    assert content["env_kwargs"]["gust_range_mps"] == list(sc.env_kwargs["gust_range_mps"])
    assert (content["seed"], content["env_id"]) == (sc.seed, V1)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"env_kwargs": {"wind_random_mps": 3.0, "turbulence": "scene"}}, "env_kwargs"),
        ({"reset_options": {"state": [4.0, 1.5, 5.3, -0.2]}}, "reset_options"),
    ],
)
def test_an_oracle_of_other_episodes_with_the_same_name_and_seed_is_refused(
    tmp_path, monkeypatch, change, field
):
    real = oracle_run.oracle_scenario("randomized", V1, False)
    kw = {**real.env_kwargs, **change.get("env_kwargs", {})}
    other = ScenarioData("randomized", V1, real.seed, 2, kw, change.get("reset_options", {}), "mine.yml")
    path = _oracle_of(tmp_path, monkeypatch, other)
    env_id, chosen = _evaluated("randomized")
    with pytest.raises(ValueError) as err:
        oracles_for(tmp_path / "o", env_id, chosen)
    msg = str(err.value)
    assert str(path) in msg and "randomized.yml" in msg and f"scenario_content.{field}" in msg


def test_an_oracle_of_the_same_scenario_is_accepted_and_one_without_a_record_warns(tmp_path, monkeypatch):
    sc = oracle_run.oracle_scenario("randomized", V1, False)
    path = _oracle_of(tmp_path, monkeypatch, sc)
    env_id, chosen = _evaluated("randomized")
    found, notes = oracles_for(tmp_path / "o", env_id, chosen)
    assert list(found) == ["randomized"] and notes == []
    data = json.loads(path.read_text())
    del data["scenario_content"]
    path.write_text(json.dumps(data))
    found, notes = oracles_for(tmp_path / "o", env_id, chosen)
    assert list(found) == ["randomized"] and any("records no scenario_content" in n for n in notes)


@pytest.mark.parametrize("env_id, folder", [(V1, "data/oracle-v1"), ("GullLanding-v0", "data/oracle-v0")])
def test_the_committed_oracles_record_their_scenarios_and_match_them(env_id, folder):
    env_id, chosen = select_scenarios(None, (), env_id)
    found, notes = oracles_for(os.path.join(ROOT, folder), env_id, chosen)
    assert found and notes == []
    assert all(rec.scenario_content is not None for rec in found.values())


# ---- item 3: values checked for range -------------------------------------------------------------
def _one_row_oracle(tmp_path, **row):
    ep = {"seed": RANDOMIZED_SEED, "success": True, "touchdown_speed_mps": 4.3, "miss_m": 0.1, **row}
    path = tmp_path / "oracle.json"
    data = {"env_id": V1, "scenario": "randomized", "first_seed": RANDOMIZED_SEED, "episodes": [ep]}
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    "row, field",
    [
        ({"touchdown_speed_mps": -1e300}, "touchdown_speed_mps"),
        ({"touchdown_speed_mps": 1e300}, "touchdown_speed_mps"),
        ({"touchdown_speed_mps": -0.5}, "touchdown_speed_mps"),
        ({"success": False, "touchdown_speed_mps": -1e300}, "touchdown_speed_mps"),
        ({"miss_m": -1.0}, "miss_m"),
        ({"touchdown_time_s": 1e300}, "touchdown_time_s"),
        ({"stall_distance_m": "far"}, "stall_distance_m"),
        ({"alpha_program": [0.4, "x"]}, "alpha_program"),
    ],
)
def test_out_of_range_oracle_values_are_refused_naming_the_field(tmp_path, row, field):
    with pytest.raises(ValueError, match=rf"oracle.json: episodes\[0\]\.{field}") as err:
        load_oracle(_one_row_oracle(tmp_path, **row))
    assert len(str(err.value)) < 300  # a short excerpt, not a 300-digit number


@pytest.mark.parametrize(
    "extra, field",
    [
        ({"success_rate": 1.5}, "success_rate"),
        ({"speed_median_mps": -1e300}, "speed_median_mps"),
        ({"scenario_content": {"env_id": V1}}, "scenario_content"),
        (
            {
                "scenario_content": {
                    "env_id": "GullLanding-v0",
                    "seed": 0,
                    "episodes": 1,
                    "env_kwargs": {},
                    "reset_options": {},
                }
            },
            "scenario_content.env_id",
        ),
    ],
)
def test_bad_oracle_summaries_are_refused_naming_the_field(tmp_path, extra, field):
    path = _one_row_oracle(tmp_path)
    data = {**json.loads(path.read_text()), **extra}
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=rf"oracle.json: {field}"):
        load_oracle(path)


def test_an_oracle_json_that_is_a_fifo_or_too_deep_is_refused(tmp_path):
    fifo = tmp_path / "oracle.json"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="regular file"):
        _within(lambda: load_oracle(fifo))
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ValueError, match="deep.json"):
        load_oracle(deep)
