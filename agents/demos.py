"""Demonstrations for SAC: the Oracle's (foresight, best found) programs as replay-buffer transitions.

``demo_transitions(oracle, env_kwargs, wrappers, env_id)`` replays each successful program of an
oracle.json (:class:`agents.oracle_compare.OracleRecord`) in the agents' env and records (obs,
action, reward, next obs, done) per frame, as the agent would have seen them. `gull train --demos`
replays them in the training env in still air (:func:`agents.agent_env.still_air`: its env_kwargs
without the wind keys; its wrappers and reward), so the oracle's scenario must draw the training's
starts without wind. A replay whose outcome or touchdown speed differs from the oracle's is refused:
each demo is the env's own episode. ``PinnedReplayBuffer`` keeps the demos in its first rows for the
whole run (SB3's buffer is circular and would overwrite them); ``prefill`` puts them there.

The demos are training data: :func:`check_demo_seeds` refuses seeds of a built-in evaluation
scenario (its first 1000 episodes).
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer

__all__ = [
    "DemoTransitions",
    "check_demo_seeds",
    "demo_transitions",
    "PinnedReplayBuffer",
    "prefill",
]

#: the replayed touchdown speed must match the oracle's within this [m/s]
SPEED_TOL_MPS = 1e-3


def check_demo_seeds(seeds, env_id: str, source: str, n_episodes: int = 1000) -> None:
    """ValueError naming ``source`` and the scenario if a seed is one of a built-in evaluation
    scenario's first ``n_episodes`` episodes (seed, seed + 1, ...)."""
    from .scenarios import builtin_scenarios

    seeds = set(int(s) for s in seeds)
    for name, sc in builtin_scenarios(env_id).items():
        first = sc.seed
        clash = sorted(s for s in seeds if first <= s < first + n_episodes)
        if clash:
            raise ValueError(
                f"{source}: seeds {clash[:5]}{' ...' if len(clash) > 5 else ''} are episodes of the "
                f"{name} evaluation scenario (seeds {first}+); demos must come from other seeds"
            )


class DemoTransitions:
    """Arrays of T transitions: obs (T, n), actions (T, 1) in the agent's action space, rewards (T,),
    next_obs (T, n), dones (T,); ``seeds``: the episodes replayed, in order."""

    def __init__(self, obs, actions, rewards, next_obs, dones, seeds):
        self.obs = np.asarray(obs, dtype=np.float32)
        self.actions = np.asarray(actions, dtype=np.float32)
        self.rewards = np.asarray(rewards, dtype=np.float32)
        self.next_obs = np.asarray(next_obs, dtype=np.float32)
        self.dones = np.asarray(dones, dtype=np.float32)
        self.seeds = list(seeds)

    def __len__(self) -> int:
        return len(self.rewards)


def _agent_action(env, alpha_rad: float) -> np.ndarray:
    """The agent's action (after RescaleAction, if any) that commands ``alpha_rad``."""
    base = env.unwrapped.action_space
    low, high = float(base.low[0]), float(base.high[0])
    space = env.action_space
    a_low, a_high = float(space.low[0]), float(space.high[0])
    frac = (float(np.clip(alpha_rad, low, high)) - low) / (high - low)
    return np.array([a_low + frac * (a_high - a_low)], dtype=np.float32)


def demo_transitions(oracle, env_kwargs: dict, wrappers, env_id: str):
    """The successful episodes of ``oracle`` (an OracleRecord) replayed as transitions.

    ``env_kwargs``: the agents' env (the training's reward and the oracle scenario's starts); each
    episode is reset with its seed. ValueError naming the file and the seed if a replay's outcome
    or touchdown speed is not the oracle's.
    """
    from .agent_env import make_agent_env

    source = oracle.path
    if oracle.env_id != env_id:
        raise ValueError(f"{source}: env_id {oracle.env_id!r}, but the training env is {env_id}")
    if oracle.nominal:
        raise ValueError(f"{source}: a nominal oracle.json has no seeds; demos need a scenario's episodes")
    env = make_agent_env(env_kwargs, wrappers=wrappers, env_id=env_id)
    obs_l, act_l, rew_l, nxt_l, done_l, seeds = [], [], [], [], [], []
    try:
        for ep in oracle.episodes:
            if not ep.get("success"):
                continue
            program = ep.get("alpha_program") or []
            if not program:
                raise ValueError(f"{source}: seed {ep['seed']} has no alpha_program")
            obs, _ = env.reset(seed=int(ep["seed"]))
            info, k = {}, 0
            while True:
                action = _agent_action(env, program[min(k, len(program) - 1)])
                nxt, reward, terminated, truncated, info = env.step(action)
                obs_l.append(obs)
                act_l.append(action)
                rew_l.append(reward)
                nxt_l.append(nxt)
                done_l.append(float(terminated))  # a time limit is not a terminal state
                obs, k = nxt, k + 1
                if terminated or truncated:
                    break
            td = info.get("touchdown", {})
            speed = td.get("speed_mps")
            if (
                info.get("outcome") != ep.get("outcome")
                or speed is None
                or (abs(speed - ep["touchdown_speed_mps"]) > SPEED_TOL_MPS)
            ):
                raise ValueError(
                    f"{source}: seed {ep['seed']} replays as {info.get('outcome')} at {speed} m/s, not "
                    f"{ep.get('outcome')} at {ep['touchdown_speed_mps']} m/s: the oracle's scenario and "
                    "these env_kwargs may draw other starts"
                )
            seeds.append(int(ep["seed"]))
    finally:
        env.close()
    if not seeds:
        raise ValueError(f"{source}: no successful episode to use as a demo")
    return DemoTransitions(obs_l, act_l, rew_l, nxt_l, done_l, seeds)


class PinnedReplayBuffer(ReplayBuffer):
    """SB3's ReplayBuffer whose first ``pinned_rows`` rows are never overwritten (the demos)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.pinned_rows = 0

    def add(self, *args, **kwargs) -> None:
        super().add(*args, **kwargs)
        if self.full and self.pos == 0:
            self.pos = self.pinned_rows


def prefill(buffer: PinnedReplayBuffer, demos: DemoTransitions, pin: bool = True) -> int:
    """Put ``demos`` in the buffer's first rows (each row holds one transition per env).

    Every transition is stored at least once; the last row is completed from the first demos. With
    ``pin`` they are never overwritten; without, the online transitions overwrite them once the
    buffer is full, as any old transition. The number of rows is returned; ValueError if they would
    take half the buffer or more.
    """
    if buffer.pos != 0 or buffer.full:
        raise ValueError("prefill: the replay buffer must be empty")
    n_envs = buffer.n_envs
    rows = -(-len(demos) // n_envs)
    if 2 * rows >= buffer.buffer_size:
        raise ValueError(
            f"prefill: {len(demos)} demo transitions take {rows} of {buffer.buffer_size} rows "
            f"({n_envs} envs a row); use a larger buffer_size or fewer demos"
        )
    idx = np.arange(rows * n_envs) % len(demos)
    shape = (rows, n_envs)
    buffer.observations[:rows] = demos.obs[idx].reshape(shape + demos.obs.shape[1:])
    buffer.next_observations[:rows] = demos.next_obs[idx].reshape(shape + demos.next_obs.shape[1:])
    buffer.actions[:rows] = demos.actions[idx].reshape(shape + demos.actions.shape[1:])
    buffer.rewards[:rows] = demos.rewards[idx].reshape(shape)
    buffer.dones[:rows] = demos.dones[idx].reshape(shape)
    buffer.timeouts[:rows] = 0.0
    buffer.pos = rows
    buffer.pinned_rows = rows if pin else 0
    return rows
