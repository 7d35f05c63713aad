"""Fingerprints of results that a refactor must not change (recorded in tests/data/pins.json).

Each function returns plain JSON data computed through the public API. ``python
tests/pins.py --write`` records them; ``tests/test_pins.py`` recomputes and compares.
Recorded before the package was split into subpackages (issue 13), so the test shows
that the move changed no episode, action or figure.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from gull_env.core.flight import REFERENCE_FLIGHT_V1_PATH

REWARD_TERMS = ("progress", "accuracy", "touchdown_speed", "success", "ditch", "stall", "effort")
PINS_PATH = Path(__file__).resolve().parent / "data" / "pins.json"
#: GullLanding-v0 keyword sets whose episodes are pinned
ENV_CASES = {
    "default": {},
    "windy": {
        "init_speed_frac": 0.10,
        "init_height_m": 0.2,
        "init_path_angle_rad": 0.05235987755982988,
        "wind_random_mps": 1.5,
        "turbulence": "light",
    },
    "gust_rate_lag": {
        "action_mode": "alpha_rate",
        "gust_mps": 1.0,
        "wind_mps": (-0.5, 0.1),
        "obs_noise_std": 0.01,
        "turbulence": "moderate",
    },
    "flat_plate_lag": {"coefficients": "flat_plate", "wing_lag_s": 0.05, "somersault_terminates": True},
}


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes())
    return h.hexdigest()


def single_env_episodes(kwargs: dict, seed: int = 7, n_episodes: int = 3) -> str:
    """Random-action episodes of ``gym.make("GullLanding-v0", **kwargs)``: every step's output."""
    import gymnasium as gym

    import gull_env  # noqa: F401

    env = gym.make("GullLanding-v0", **kwargs)
    env.action_space.seed(seed)
    rows = []
    obs, _ = env.reset(seed=seed)
    rows.append(obs)
    for _ in range(n_episodes):
        while True:
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            rows.append(
                np.concatenate([obs, [r, term, trunc], list(info["reward_terms"].values()), [info["t_s"]]])
            )
            if term or trunc:
                td = info["touchdown"]
                rows.append([float(v) for v in td.values()])
                obs, _ = env.reset()
                rows.append(obs)
                break
    return _digest(*rows)


def vector_env_steps(kwargs: dict, n_envs: int = 8, n_steps: int = 400, seed: int = 3) -> str:
    """Random-action steps of the batched vector env (autoreset included)."""
    import gymnasium as gym

    import gull_env  # noqa: F401

    venv = gym.make_vec("GullLanding-v0", num_envs=n_envs, vectorization_mode="vector_entry_point", **kwargs)
    venv.action_space.seed(seed)
    obs, _ = venv.reset(seed=seed)
    rows = [obs]
    for _ in range(n_steps):
        obs, r, term, trunc, info = venv.step(venv.action_space.sample())
        # the values of the infos, without Gymnasium's "_key" masks (added in issue 14); a step
        # where every sub-env resets carries no reward terms: they were all zero before
        terms = info.get("reward_terms") or {k: np.zeros(n_envs) for k in REWARD_TERMS}
        rows += [obs, r, term, trunc, info["t_s"], *(v for k, v in terms.items() if not k.startswith("_"))]
        if "touchdown" in info:
            rows += [info["touchdown"][k] for k in sorted(info["touchdown"]) if not k.startswith("_")]
    return _digest(*rows)


def _model_actions_array(algo: str, n_obs: int = 64, seed: int = 0) -> np.ndarray:
    """Actions of a committed model on fixed raw observations."""
    from agents.loading import load_agent

    rng = np.random.default_rng(seed)
    obs = np.column_stack(
        [
            rng.uniform(-6, 0.2, n_obs),
            rng.uniform(-1, 1, n_obs),
            rng.uniform(2, 7, n_obs),
            rng.uniform(-3, 1, n_obs),
            rng.uniform(0, 1.5, n_obs),
            rng.uniform(1.0, 3.0, n_obs),
        ]
    ).astype(np.float32)
    act, _ = load_agent(algo).predict(obs, deterministic=True)
    return act


def model_actions(algo: str, n_obs: int = 64, seed: int = 0) -> str:
    """Actions of a committed model on fixed raw observations, as float hex strings' digest."""
    return _digest(_model_actions_array(algo, n_obs, seed))


def model_action_values(algo: str, n_obs: int = 64, seed: int = 0) -> list[float]:
    """The actions of :func:`model_actions` themselves (float32 values as floats).

    The digest is bit for bit, and PyTorch's float32 kernels round differently on different
    CPUs (AVX-512 against AVX2): on another machine the values are compared with a tolerance.
    """
    return [float(a) for a in np.asarray(_model_actions_array(algo, n_obs, seed)).ravel()]


def sweep_result() -> dict:
    import gull_env

    # the reference flight v1 (the pins were recorded on it; v2 replaced the default file)
    r = gull_env.sweep(gull_env.load_flight(REFERENCE_FLIGHT_V1_PATH), v0=gull_env.TABLE1_V0_MPS)
    return {
        "best_fit": list(r.best_fit),
        "best_J": r.best_J.hex(),
        "counts": r.pattern_counts(),
        "J_and_final_state": _digest(r.J, r.final_state, r.pattern_code),
    }


def evaluation_table() -> str:
    import tempfile

    from agents.evaluation import evaluate

    with tempfile.TemporaryDirectory() as d:
        evaluate(
            d,
            ("seagull", "ppo", "sac", "glide", "flare"),
            ("nominal", "randomized", "windy"),
            20,
            progress=False,
            figures=False,
        )
        # the table and strategies as recorded; the protocol's sections (intervals, ...) follow them
        return (Path(d) / "evaluation.md").read_text().split("\n## ", 1)[0]


def compute() -> dict:
    return {
        "single_env": {name: single_env_episodes(kw) for name, kw in ENV_CASES.items()},
        "vector_env": {name: vector_env_steps(kw) for name, kw in ENV_CASES.items()},
        "vector_env_parallel": vector_env_steps(ENV_CASES["windy"], n_envs=300, n_steps=200),
        "model_actions": {algo: model_actions(algo) for algo in ("ppo", "sac")},
        "sweep": sweep_result(),
        "evaluation_md": evaluation_table(),
    }


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        raise SystemExit("usage: python tests/pins.py --write   (records tests/data/pins.json)")
    PINS_PATH.write_text(json.dumps(compute(), indent=2) + "\n")
    print(f"wrote {PINS_PATH}")
