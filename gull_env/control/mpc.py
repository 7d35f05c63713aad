"""A causal model-predictive controller (MPC) of GullLanding-v1: the oracle's model, re-planned as it flies.

At every frame the controller sees only the observation and its own history. From the sensed
airflow it estimates the wind of the frame just flown, w = v - u (ground velocity minus the
air-relative velocity of the airspeed and air path angle), and forecasts the wind ahead as
constant (:data:`WIND_MODELS`: the last estimate held, an exponentially filtered one, or still
air, which ignores the airflow: a wrong wind model). Every ``replan_every`` frames it solves the
oracle's problem (:mod:`gull_env.control.oracle`: CasADi/Ipopt multiple shooting on the env's own
frames, minimum touchdown speed subject to a successful perch) from the current state under that
forecast, and flies the plan's commands until the next re-plan.

Every plan starts from the last one, shifted to now (the first from the plan of the model's
nominal episode, found once per process), and solves with the event in the sub-step the last
plan perched in. Only when the model says that fails does it try a few neighbouring sub-steps
(and not again while every re-plan fails); a first plan that still fails is the oracle's search
from its warm starts. Candidates are judged by flying them in the model: an env of the model's
coefficients and mass, in the forecast wind, from the current state. No future wind and no
random draw of the episode is used.

Model error is an option: ``coef_scale`` multiplies C_l_max and C_d_max, ``mass_scale`` the mass.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from ..envs.config import DRAW_KWARGS, WIND_KWARGS
from ..envs.layout import (
    OBS_AIR_PATH_ANGLE,
    OBS_AIRSPEED,
    OBS_ALPHA,
    OBS_DX,
    OBS_DZ,
    OBS_NAMES_V1,
    OBS_TIME_LEFT,
    OBS_VX,
    OBS_VZ,
)
from ..envs.registration import ENV_ID_V1
from .oracle import OracleOptions, ProgramPool, search_pool
from .oracle_episode import ENV_CLASSES, Episode, EpisodeSpec, setup_episode, warm_programs
from .oracle_solve import solve_event

__all__ = ["MPCOptions", "MPCController", "MPCPolicy", "WIND_MODELS", "wind_estimate", "model_kwargs"]

#: the wind forecasts: ``hold`` the last estimate, ``filter`` an exponential filter of the estimates
#: (time constant ``wind_filter_s``), ``still`` still air whatever the airflow says (a wrong model)
WIND_MODELS = ("hold", "filter", "still")
#: env keywords the model leaves out: the episode's draws, gust and turbulence, and rendering (its steady
#: wind_mps stays: the nominal plan's wind; every re-plan puts the forecast there)
RANDOM_KWARGS = (*(k for k in WIND_KWARGS if k != "wind_mps"), *DRAW_KWARGS, "render_mode")
#: the oracle's search options of the first plan and of a fallback search
FIRST_PLAN = OracleOptions(n_random=4, n_starts=1)
#: the model's nominal plans, by model (MPCController._nominal)
_NOMINAL: dict = {}
#: a re-plan that fails in the model tries the event this many sub-steps away (nearest first), and only
#: if the re-plan before it succeeded in the model
FALLBACK_STEPS = (1, -1, 2, -2)
#: of a re-plan from the last plan: the exact pieces only, fewer rounds
REPLAN = OracleOptions(n_starts=1, smooth_start=False, mode_rounds=2, max_iter=60)


@dataclass(frozen=True)
class MPCOptions:
    """Settings of the controller (hashable; the docs' reference lists them)."""

    replan_every: int = 3  # frames between re-plans (1: every frame)
    horizon_frames: int | None = None  # the event must lie within this many frames (None: the time limit)
    wind_model: str = "hold"  # WIND_MODELS
    wind_filter_s: float = 0.1  # time constant of the "filter" forecast [s]
    coef_scale: float = 1.0  # the model's C_l_max and C_d_max are the env's times this
    mass_scale: float = 1.0  # the model's mass is the env's times this

    def __post_init__(self):
        if (
            isinstance(self.replan_every, bool)
            or not isinstance(self.replan_every, int)
            or self.replan_every < 1
        ):
            raise ValueError(f"replan_every must be a whole number of frames >= 1, got {self.replan_every!r}")
        h = self.horizon_frames
        if h is not None and (isinstance(h, bool) or not isinstance(h, int) or h < 1):
            raise ValueError(f"horizon_frames must be a whole number of frames >= 1 or None, got {h!r}")
        if self.wind_model not in WIND_MODELS:
            raise ValueError(f"wind_model must be one of {', '.join(WIND_MODELS)}, got {self.wind_model!r}")
        for name in ("wind_filter_s", "coef_scale", "mass_scale"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= 10):
                raise ValueError(f"{name} must be a number in (0, 10], got {v!r}")


def wind_estimate(obs: np.ndarray) -> np.ndarray:
    """The wind (w_x', w_z) [m/s] of the frame just flown, from one v1 observation: v - u, with the
    air-relative velocity u of the sensed airspeed and air path angle."""
    speed, angle = float(obs[OBS_AIRSPEED]), float(obs[OBS_AIR_PATH_ANGLE])
    return np.array(
        [obs[OBS_VX] - speed * math.cos(angle), obs[OBS_VZ] - speed * math.sin(angle)], dtype=np.float64
    )


def model_kwargs(env_kwargs: dict, config, opts: MPCOptions) -> dict:
    """The model's env keywords: the episode's, without its random draws, with the model error."""
    out = {k: v for k, v in env_kwargs.items() if k not in RANDOM_KWARGS and k != "species"}
    out["cl_max"] = config.cl_max * opts.coef_scale
    out["cd_max"] = config.cd_max * opts.coef_scale
    out["params"] = dataclasses.replace(config.params, mass_kg=config.params.mass_kg * opts.mass_scale)
    return out


class MPCController:
    """The controller of one episode: :meth:`reset` at its start, :meth:`act` at every frame."""

    def __init__(
        self, env_kwargs: dict | None = None, opts: MPCOptions | None = None, env_id: str = ENV_ID_V1
    ):
        if env_id != ENV_ID_V1:
            raise ValueError(f"the MPC controls {ENV_ID_V1} (it senses the airflow), got env_id {env_id!r}")
        env_kwargs = dict(env_kwargs or {})
        if env_kwargs.get("observe_airflow", True) is False:
            raise ValueError(
                "the MPC estimates the wind from the sensed airflow: observe_airflow must be True"
            )
        if env_kwargs.get("action_mode", "alpha") != "alpha":
            raise ValueError("the MPC's commands are alphas: action_mode must be 'alpha'")
        self.env_id, self.opts = env_id, opts or MPCOptions()
        opts = self.opts
        cfg = ENV_CLASSES[env_id].config_class(**env_kwargs)
        self.model = model_kwargs(env_kwargs, cfg, opts)
        base = ENV_CLASSES[env_id].config_class(**self.model)
        self.kp = base.kernel_params()  # fixed: one NLP per size for the whole run (the wind is a parameter)
        self.buoy = np.array(base.buoy_m, dtype=np.float64)
        self.dt, self.max_frames, self.substeps = base.frame_dt_s, int(base.max_frames), int(base.substeps)
        self.reset()

    def reset(self) -> None:
        self.frame = 0
        self.plan: np.ndarray | None = None  # commands from frame plan_frame on
        self.plan_frame = 0
        self.event_segment = 0  # the plan's event sub-step, counted from plan_frame
        self.wind: np.ndarray | None = None
        self.hopeless = False  # the last re-plan found no success in the model: no neighbours searched
        self.solve_s: list[float] = []  # wall time of each re-plan
        self.frame_s: list[float] = []  # wall time of each act()
        self.frame_cpu_s: list[float] = []  # and this process's CPU time

    # ----- the wind forecast ---------------------------------------------------
    def _forecast(self, measured: np.ndarray) -> np.ndarray:
        o = self.opts
        if o.wind_model == "still":
            return np.zeros(2)
        if o.wind_model == "hold" or self.wind is None:
            self.wind = measured
        else:
            a = 1.0 - math.exp(-self.dt / o.wind_filter_s)
            self.wind = self.wind + a * (measured - self.wind)
        return self.wind

    # ----- planning --------------------------------------------------------------
    def _episode(self, state: np.ndarray, wind: np.ndarray) -> tuple[EpisodeSpec, Episode]:
        """The model's episode from ``state`` (x, z, vx, vz, alpha) now, in the forecast ``wind``."""
        left = self.max_frames - self.frame
        if self.opts.horizon_frames is not None:
            left = min(left, self.opts.horizon_frames)
        kwargs = {**self.model, "wind_mps": (float(wind[0]), float(wind[1])), "time_limit_s": left * self.dt}
        spec = EpisodeSpec(
            self.env_id, kwargs, None, {"state": [float(v) for v in state], "buoy": list(self.buoy)}
        )
        cfg = ENV_CLASSES[self.env_id].config_class(**kwargs)
        frames = int(cfg.max_frames)
        return spec, Episode(spec, cfg, self.kp, state.copy(), self.buoy.copy(), np.tile(wind, (frames, 1)))

    def _nominal(self) -> tuple[np.ndarray, int]:
        """(program, event sub-step) of the model's nominal episode (its nominal start and wind):
        the first plan's warm start, found once per process and model (nothing of an episode)."""
        key = repr((self.env_id, sorted(self.model.items())))
        if key not in _NOMINAL:
            spec = EpisodeSpec(self.env_id, self.model, None, {"nominal": True})
            ep = setup_episode(spec)
            pool = ProgramPool(spec, int(ep.config.max_frames), "min_speed", 0.0)
            pool.add(list(warm_programs(ep, FIRST_PLAN.n_random, 0)), "warm")
            search_pool(pool, ep, spec, FIRST_PLAN, "min_speed", 0.0)
            best = pool.best()
            _NOMINAL[key] = (pool.programs[best], int(pool.rep["segment"][best]))
        return _NOMINAL[key]

    def _replan(self, state: np.ndarray, wind: np.ndarray) -> None:
        """A new plan from ``state`` under the forecast ``wind``: from the last plan (the first
        time: the nominal plan), at its event sub-step, then its neighbours, and at the first
        frame, if the model still says it fails, the oracle's search from its warm starts."""
        spec, ep = self._episode(state, wind)
        n = int(ep.config.max_frames)
        first = self.plan is None
        if first:
            self.plan, self.event_segment = self._nominal()
            self.plan_frame = self.frame
        pool = ProgramPool(spec, n, "min_speed", 0.0)
        shift = self.frame - self.plan_frame
        last = self.plan[min(shift, self.plan.size - 1) :]
        pool.add([last], "last plan")
        m = self.event_segment - shift * self.substeps
        if 1 <= m < n * self.substeps:
            found = solve_event(ep, m, "min_speed", 0.0, REPLAN, last, False)
            if found:
                pool.add(found, f"re-plan, event in sub-step {m + 1}")
            if not pool.rep["success"][pool.best()] and not self.hopeless:
                self._neighbours(pool, ep, m, last)
        if first and not pool.rep["success"][pool.best()]:
            pool.add(list(warm_programs(ep, FIRST_PLAN.n_random, 0)), "warm")
            search_pool(pool, ep, spec, FIRST_PLAN, "min_speed", 0.0)
        best = pool.best()
        self.plan, self.plan_frame = pool.programs[best], self.frame
        self.event_segment = int(pool.rep["segment"][best])
        self.hopeless = not bool(pool.rep["success"][best])

    def _neighbours(self, pool, ep: Episode, m: int, program: np.ndarray) -> None:
        """The model says the plan fails: solve with the event in the sub-steps next to ``m``
        (FALLBACK_STEPS away, nearest first), until one succeeds in the model."""
        n_seg = int(ep.config.max_frames) * self.substeps
        for d in FALLBACK_STEPS:
            if not 1 <= m + d < n_seg:
                continue
            found = solve_event(ep, m + d, "min_speed", 0.0, REPLAN, program, False)
            if found and pool.add(found, f"re-plan, event in sub-step {m + d + 1}")["success"].any():
                return

    def act(self, obs) -> float:
        """alpha [rad] for this frame, from one v1 observation (OBS_NAMES_V1)."""
        t0, c0 = time.perf_counter(), time.process_time()
        obs = np.asarray(obs, dtype=np.float64).reshape(-1)
        if obs.size != len(OBS_NAMES_V1):
            raise ValueError(
                f"the MPC needs {ENV_ID_V1}'s observation of {len(OBS_NAMES_V1)} entries, got {obs.size}"
            )
        wind = self._forecast(wind_estimate(obs))
        due = self.plan is None or self.frame - self.plan_frame >= self.opts.replan_every
        if due and self.frame < self.max_frames:
            state = np.array(
                [
                    obs[OBS_DX] + self.buoy[0],
                    obs[OBS_DZ] + self.buoy[1],
                    obs[OBS_VX],
                    obs[OBS_VZ],
                    obs[OBS_ALPHA],
                ]
            )
            t1 = time.perf_counter()
            self._replan(state, wind)
            self.solve_s.append(time.perf_counter() - t1)
        k = min(self.frame - self.plan_frame, self.plan.size - 1)
        self.frame += 1
        self.frame_s.append(time.perf_counter() - t0)
        self.frame_cpu_s.append(time.process_time() - c0)
        return float(self.plan[k])


class MPCPolicy:
    """The controller with SB3's ``predict`` signature, one :class:`MPCController` per row of the batch.

    A row's controller is reset where ``episode_start`` is True (SB3's evaluation passes it), and
    where the time left grows (a vector env's autoreset began a new episode).
    """

    def __init__(
        self, env_kwargs: dict | None = None, opts: MPCOptions | None = None, env_id: str = ENV_ID_V1
    ):
        self.env_kwargs, self.opts, self.env_id = dict(env_kwargs or {}), opts or MPCOptions(), env_id
        self.controllers: list[MPCController] = []
        self._time_left: np.ndarray = np.zeros(0)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float64)
        batch = obs.reshape(1, -1) if obs.ndim == 1 else obs
        while len(self.controllers) < batch.shape[0]:
            self.controllers.append(MPCController(self.env_kwargs, self.opts, self.env_id))
        n = batch.shape[0]
        starts = np.zeros(n, bool) if episode_start is None else np.asarray(episode_start, bool).reshape(n)
        if self._time_left.size == n:
            starts = starts | (batch[:, OBS_TIME_LEFT] > self._time_left + 1e-6)
        self._time_left = batch[:, OBS_TIME_LEFT].copy()
        out = np.empty((batch.shape[0], 1), np.float32)
        for i, row in enumerate(batch):
            c = self.controllers[i]
            if starts[i] and c.frame:
                c.reset()
            out[i, 0] = c.act(row)
        return (out[0] if obs.ndim == 1 else out), state
