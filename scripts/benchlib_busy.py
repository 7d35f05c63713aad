"""Benchmarks behind scripts/bench_busy.py: idle against busy, each beside its named peer.

Every figure is measured with the machine idle and with every core but one running a
busy loop (:func:`benchlib_load.busy_cores`), in the same run, interleaved repeat by
repeat so that a slow spell of the machine hits both alike. The peers are measured
under the same load: CartPole-v1's vector env for the env, SB3 PPO on Pendulum-v1 for
training.
"""

from __future__ import annotations

import contextlib
import statistics
import subprocess
import sys
import tempfile
import time

from benchlib_load import busy_cores

__all__ = ["vector_sps", "command_s", "ppo_pendulum_s", "sweep_s", "bench_busy"]

PPO_PENDULUM = (
    "import stable_baselines3 as sb3; "
    "sb3.PPO('MlpPolicy', 'Pendulum-v1', seed=0, device='cpu').learn({steps})"
)


def vector_sps(env_id: str, num_envs: int, n_steps: int = 200, seed: int = 0) -> float:
    """Env-steps per second of ``gym.make_vec(env_id, num_envs)`` (its vector entry point), random actions."""
    import gymnasium as gym

    import gull_env  # noqa: F401

    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    venv.reset(seed=seed)
    venv.action_space.seed(seed)
    actions = [venv.action_space.sample() for _ in range(16)]
    for k in range(5):  # warm-up (kernel load)
        venv.step(actions[k])
    t0 = time.perf_counter()
    for k in range(n_steps):
        venv.step(actions[k % 16])
    sps = num_envs * n_steps / (time.perf_counter() - t0)
    venv.close()
    return sps


def command_s(argv: list[str]) -> float:
    """Wall time [s] of a command in a fresh process (checked to succeed)."""
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True)
    return time.perf_counter() - t0


def gull_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "gull_env.cli", *args]


def ppo_pendulum_s(steps: int) -> float:
    return command_s([sys.executable, "-c", PPO_PENDULUM.format(steps=steps)])


def sweep_s(repeats: int = 5) -> float:
    """Median wall time [s] of the paper's full sweep, in this process."""
    import gull_env

    flight = gull_env.load_reference_flight()
    gull_env.sweep(flight, v0=gull_env.TABLE1_V0_MPS)  # load the compiled kernel
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        gull_env.sweep(flight, v0=gull_env.TABLE1_V0_MPS)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _items(train_steps: int, eval_episodes: int, out: str) -> dict:
    return {
        "vector_1024_gull_sps": lambda: vector_sps("GullLanding-v0", 1024),
        "vector_1024_cartpole_sps": lambda: vector_sps("CartPole-v1", 1024),
        "vector_4096_gull_sps": lambda: vector_sps("GullLanding-v0", 4096),
        "vector_4096_cartpole_sps": lambda: vector_sps("CartPole-v1", 4096),
        "gull_train_ppo_s": lambda: command_s(
            gull_cmd(
                "train",
                "--algo",
                "ppo",
                "--timesteps",
                str(train_steps),
                "--out",
                f"{out}/ppo.zip",
                "--force",
                "--no-progress",
            )
        ),
        "sb3_ppo_pendulum_s": lambda: ppo_pendulum_s(train_steps),
        "gull_evaluate_s": lambda: command_s(
            gull_cmd(
                "evaluate",
                "--episodes",
                str(eval_episodes),
                "--out",
                f"{out}/evaluate",
                "--force",
                "--no-progress",
            )
        ),
        "sweep_s": sweep_s,
    }


def bench_busy(
    repeats: int = 3, train_steps: int = 16384, eval_episodes: int = 100, only=None, progress: bool = True
) -> dict:
    """Median of ``repeats`` for each item, idle and busy, and the derived ratios."""
    from tqdm.auto import tqdm

    runs: dict = {"idle": {}, "busy": {}}
    with tempfile.TemporaryDirectory() as out:
        items = _items(train_steps, eval_episodes, out)
        if only:
            items = {k: v for k, v in items.items() if any(k.startswith(o) for o in only)}
        bar = tqdm(total=repeats * 2 * len(items), desc="bench_busy", disable=not progress)
        for _ in range(repeats):
            for load in ("idle", "busy"):
                with busy_cores() if load == "busy" else contextlib.nullcontext():
                    time.sleep(0.5)  # let the busy loops start
                    for name, fn in items.items():
                        runs[load].setdefault(name, []).append(fn())
                        bar.update()
        bar.close()
    med = {load: {k: statistics.median(v) for k, v in per.items()} for load, per in runs.items()}
    ratios = {}
    for load, m in med.items():
        for n in (1024, 4096):
            if f"vector_{n}_gull_sps" in m and f"vector_{n}_cartpole_sps" in m:
                ratios[f"vector_{n}_vs_cartpole_{load}"] = (
                    m[f"vector_{n}_gull_sps"] / m[f"vector_{n}_cartpole_sps"]
                )
    for name in ("gull_train_ppo_s", "sb3_ppo_pendulum_s", "gull_evaluate_s", "sweep_s"):
        if name in med["idle"]:
            ratios[f"{name}_busy_over_idle"] = med["busy"][name] / med["idle"][name]
    return {
        "repeats": repeats,
        "train_steps": train_steps,
        "eval_episodes": eval_episodes,
        "median": med,
        "ratios": ratios,
        "runs": runs,
    }
