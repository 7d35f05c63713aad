import json

import pytest

from gull_env.cli import main
from gull_env.paper.reproduce import OUTPUT_FILES


def test_gull_reproduce_end_to_end(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 0
    for name in OUTPUT_FILES:
        assert (out / name).stat().st_size > 0, name
    s = json.loads((out / "summary.json").read_text())
    assert set(s) >= {"best_fit", "patterns", "pattern_counts", "overshoot_m", "timings_s"}
    assert (s["best_fit"]["cl_max"], s["best_fit"]["cd_max"]) == (2.25, 1.25)
    assert s["patterns"] == {"1.0,5.0": "falling", "5.0,5.0": "up_and_down", "9.0,5.0": "somersault"}
    assert sum(s["pattern_counts"].values()) == 1681
    assert s["overshoot_m"] > 0
    assert s["flight"]["is_reconstruction"] is True
    lines = (out / "sweep.csv").read_text().splitlines()
    assert lines[0].startswith("cl_max,cd_max,pattern,J_m") and len(lines) == 1682
    printed = capsys.readouterr().out
    assert "(2.25, 1.25)" in printed and "reconstruction" in printed
    # a second run refuses to overwrite without --force
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 2
    assert "--force" in capsys.readouterr().err


def test_reproduce_on_a_user_flight(tmp_path):
    from gull_env import load_reference_flight, save_flight
    from gull_env.core.flight import Flight

    ref = load_reference_flight()
    mine = Flight(
        t=ref.t, x=ref.x, z=ref.z, theta=ref.theta, phi=ref.phi, alpha=ref.alpha, comments=("user test",)
    )
    path = save_flight(tmp_path / "mine.csv", mine)
    assert main(["reproduce", "--flight", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["flight"]["is_reconstruction"] is False
    assert s["model"]["v0_mps"] == pytest.approx([5.3, -0.2], abs=0.01)  # from the frames
