"""The compiled-code cache: an edit of any source file must change the next run's result."""

import shutil
import subprocess
import sys
from pathlib import Path

import gull_env

STEP = (
    "import numpy as np, gymnasium as gym, gull_env\n"
    "env = gym.make('GullLanding-v0'); env.reset(seed=0)\n"
    "print(repr(float(env.step(np.array([0.4], np.float32))[0][3])))\n"
)


def _first_step_vz(root: Path) -> float:
    out = subprocess.run(
        [sys.executable, "-c", STEP],
        cwd=root,
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "HOME": str(root)},
    )
    return float(out.stdout.strip().splitlines()[-1])


def test_editing_an_inlined_physics_function_recompiles(tmp_path):
    src = Path(gull_env.__file__).resolve().parent
    shutil.copytree(src, tmp_path / "gull_env")  # with its __pycache__: a warm cache
    before = _first_step_vz(tmp_path)
    again = _first_step_vz(tmp_path)  # from the cache this copy wrote
    physics = tmp_path / "gull_env" / "core" / "physics.py"
    text = physics.read_text()
    assert "cl * ux - cd * uz) - g" in text
    physics.write_text(text.replace("cl * ux - cd * uz) - g", "cl * ux - cd * uz) - 100.0 * g"))
    after = _first_step_vz(tmp_path)
    assert before == again
    # a hundredfold gravity over one frame (1/59.94 s) changes v_z by about -16 m/s
    assert after < before - 10.0
