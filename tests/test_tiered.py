"""The plain-Python tier of the kernels gives the compiled kernels' bits (gull_env.core.tiered)."""

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import gull_env.core.tiered as tiered_module
import gull_env.envs.batch as batch_module
from gull_env.core.tiered import Tiered
from gull_env.envs import kernel
from gull_env.envs.landing_env_v1 import GullLandingV1VectorEnv
from gull_env.envs.landing_vector_env import GullLandingVectorEnv

ROOT = Path(__file__).resolve().parent.parent
WINDY_V0 = dict(
    init_speed_frac=0.1, init_height_m=0.2, init_path_angle_rad=0.05, wind_random_mps=1.5, turbulence="light"
)
WINDY_V1 = dict(
    WINDY_V0,
    turbulence="scene",
    gust_range_mps=[-0.5, 0.5],
    gust_start_range_s=[0.0, 1.0],
    gust_length_range_s=[0.2, 0.8],
)
CASES = {
    "v0 nominal": (GullLandingVectorEnv, {}),
    "v0 windy": (GullLandingVectorEnv, WINDY_V0),
    "v0 alpha rate": (GullLandingVectorEnv, dict(WINDY_V0, action_mode="alpha_rate")),
    "v0 wing lag": (GullLandingVectorEnv, dict(WINDY_V0, wing_lag_s=0.05)),
    "v1 flat plate": (GullLandingV1VectorEnv, dict(WINDY_V1, coefficients="flat_plate")),
    "v1 windy": (GullLandingV1VectorEnv, WINDY_V1),
    "v1 windy, wing lag": (GullLandingV1VectorEnv, dict(WINDY_V1, wing_lag_s=0.05)),
}


def _episodes(cls, kwargs, plain: bool, monkeypatch, n=24, steps=200, seed=7):
    if plain:
        monkeypatch.setattr(batch_module, "frame_kernel", kernel.frame_kernel.call_plain)
        monkeypatch.setattr(batch_module, "write_obs_rows", kernel.write_obs_rows.call_plain)
    else:
        monkeypatch.setattr(batch_module, "frame_kernel", kernel.frame_kernel.dispatcher)
        monkeypatch.setattr(batch_module, "write_obs_rows", kernel.write_obs_rows.dispatcher)
    env = cls(num_envs=n, **kwargs)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    held = np.linspace(-0.6, 1.9, n)  # a held angle per sub-env, past the action range at both ends
    for _ in range(steps):
        obs, reward, _, _, _ = env.step((held + rng.normal(0.0, 0.1, n)).astype(np.float32))
        b = env._batch
        out += [obs, reward, b.state.copy(), b.touchdown.copy(), b.terms.copy(), b.outcome.copy()]
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_plain_python_tier_gives_the_compiled_bits(case, monkeypatch):
    cls, kwargs = CASES[case]
    compiled = _episodes(cls, kwargs, False, monkeypatch)
    plain = _episodes(cls, kwargs, True, monkeypatch)
    assert len(np.unique(np.concatenate(compiled[6::6]))) > 1  # episodes ended (and restarted)
    for a, b in zip(compiled, plain, strict=True):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("why", ["a large call", "the plain-Python budget spent"])
def test_a_call_waits_for_the_compiled_kernel_after(why):
    calls = []

    class Fake:  # a dispatcher whose compile is recorded; its plain tier must not run
        py_func = staticmethod(lambda x: calls.append("plain"))
        __doc__ = ""

        def compile(self, signature):
            calls.append("compile")

        def __call__(self, x):
            calls.append("compiled")

    t = Tiered(Fake(), max_rows=4, first_rows=4)
    if why == "a large call":
        t._early_call((np.zeros(10),))  # 10 rows > 4: waits for the compile, then the compiled call
    else:
        t.plain_s = tiered_module.PLAIN_BUDGET_S
        t._early_call((np.zeros(2),))
    assert calls == ["compile", "compiled"] and t.compiled and t.interpreted_calls == 0


def test_the_first_call_may_be_larger_and_the_next_large_one_waits():
    calls = []
    go = threading.Event()

    class Fake:  # its compile runs until the test lets it finish
        py_func = staticmethod(lambda x: calls.append("plain"))
        __doc__ = ""

        def compile(self, signature):
            go.wait(10)
            calls.append("compile")

        def __call__(self, x):
            calls.append("compiled")

    t = Tiered(Fake(), max_rows=4, first_rows=16)
    t._early_call((np.zeros(10),))  # the first call: 10 rows <= 16 answer as plain Python at once
    assert calls == ["plain"] and t.interpreted_calls == 1
    go.set()
    t._early_call((np.zeros(10),))  # a later call of 10 rows > 4 waits for the compiled kernel
    assert calls == ["plain", "compile", "compiled"] and t.interpreted_calls == 1
    assert Tiered(Fake(), max_rows=64, first_rows=8).first_rows == 64


_FRESH = """
import json, os, numpy as np
import gull_env
from gull_env.envs import kernel
from gull_env.envs.landing_vector_env import GullLandingVectorEnv
env = GullLandingVectorEnv(num_envs=3)
obs, _ = env.reset(seed=3)
rows = [obs.tolist()]
for k in range(120):
    obs, r, te, tr, _ = env.step(np.full(3, 0.2 + 0.01 * k, np.float32))
    rows.append([obs.tolist(), r.tolist()])
first = kernel.frame_kernel.interpreted_calls
kernel.frame_kernel.wait()
pid = os.fork()  # the compile is done: a child steps at once
if pid == 0:
    env.step(np.zeros(3, np.float32))
    os._exit(0)
_, status = os.waitpid(pid, 0)
print(json.dumps({"rows": rows, "interpreted": first, "compiled": kernel.frame_kernel.compiled,
                  "child": os.waitstatus_to_exitcode(status)}))
"""


def _fresh_process(tiered: str) -> dict:
    env = {**os.environ, "GULL_DISABLE_CACHE": "1", "GULL_TIERED": tiered}  # no cache: a cold kernel
    out = subprocess.run(
        [sys.executable, "-c", _FRESH], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_a_cold_process_answers_in_plain_python_then_compiled_with_the_same_episodes():
    tiered, numba_only = _fresh_process("1"), _fresh_process("0")
    assert tiered["interpreted"] >= 1  # the first steps did not wait for the compile
    assert numba_only["interpreted"] == 0
    assert tiered["compiled"] and numba_only["compiled"]
    assert tiered["rows"] == numba_only["rows"]  # the same episodes, to the bit
    assert tiered["child"] == numba_only["child"] == 0


_NO_JIT = """
import json, numpy as np, gymnasium as gym
import gull_env
from gull_env.envs.landing_vector_env import GullLandingVectorEnv
out = {}
windy = {"wind_random_mps": 1.5, "turbulence": "scene"}
for env_id, kw in (("GullLanding-v0", {}), ("GullLanding-v1", windy)):
    env = gym.make(env_id, **kw)
    obs, _ = env.reset(seed=3)
    rows = []
    for k in range(200):
        obs, r, te, tr, info = env.step(np.array([0.35 + 0.004 * k], np.float32))
        rows.append([obs.tolist(), r])
        if te or tr:
            break
    out[env_id] = [rows, info["outcome"]]
venv = GullLandingVectorEnv(num_envs=5)
obs, _ = venv.reset(seed=1)
out["vector"] = [venv.step(np.full(5, 0.5))[1].tolist() for _ in range(40)]
from gull_env.envs import kernel
from gull_env.core.tiered import Tiered
print(json.dumps([out, isinstance(kernel.frame_kernel, Tiered)]))
"""


def test_numba_disable_jit_runs_the_envs_as_plain_python_with_the_compiled_episodes():
    """NUMBA_DISABLE_JIT=1 (numba's debugging switch) runs every kernel as Python: the same episodes."""
    runs = {}
    for flag in ("0", "1"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": flag}
        out = subprocess.run(
            [sys.executable, "-c", _NO_JIT], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
        )
        assert out.returncode == 0, out.stderr
        runs[flag], compiled = json.loads(out.stdout.strip().splitlines()[-1])
        assert compiled == (flag == "0")  # with the switch, no numba dispatcher behind the kernel
    assert runs["1"]["GullLanding-v0"][1] != "flying" and runs["1"]["GullLanding-v1"][1] != "flying"
    assert runs["1"] == runs["0"]
