"""`gull sweep`: the N-D sweep in this process (no Dask): the paper's sweep bit for bit, the wind against
the core's `simulate`, chunking, bad --grid specs, the outputs and the slice figure."""

import csv
import json

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline

from gull_env.cli import main
from gull_env.core.coefficients import PaperCoefficients
from gull_env.core.constants import TABLE1_V0_MPS
from gull_env.core.flight import REFERENCE_FLIGHT_PATH, load_flight
from gull_env.core.physics import simulate
from gull_env.paper.reproduce import reproduce
from gull_env.paper.sweep import classify, nearest_x_cost, sweep
from gull_env.scale.drive import drive
from gull_env.scale.grid import parse_fixed, parse_grid
from gull_env.scale.sweep_nd import plan_sweep, sweep_nd

PAPER_AXES = ["cl_max=0:10:41", "cd_max=0:10:41"]
END = ("x_end_m", "z_end_m", "vx_end_mps", "vz_end_mps")


@pytest.fixture(scope="module")
def flight():
    return load_flight(REFERENCE_FLIGHT_PATH)


@pytest.fixture(scope="module")
def paper_nd():
    return sweep_nd(PAPER_AXES)


def test_the_paper_axes_equal_the_paper_sweep_bit_for_bit(flight, paper_nd):
    ref = sweep(flight, v0=TABLE1_V0_MPS)  # what `gull reproduce` runs on the reference flight
    assert np.array_equal(paper_nd.axes[0].values, ref.cl_max)
    assert np.array_equal(paper_nd.J, ref.J)  # exact: no tolerance
    assert np.array_equal(paper_nd.pattern_code, ref.pattern_code)
    assert np.array_equal(np.stack([paper_nd.values[k] for k in END], axis=-1), ref.final_state)
    assert paper_nd.best()["cl_max"] == ref.best_fit[0] and paper_nd.best()["cd_max"] == ref.best_fit[1]


def test_the_paper_axes_equal_gull_reproduce_csv(tmp_path, paper_nd):
    reproduce(tmp_path / "rep", figures=False, progress=False)
    with (tmp_path / "rep" / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 41 * 41
    flat_j = paper_nd.J.ravel()
    pattern = np.array(["falling", "up_and_down", "somersault"])[paper_nd.pattern_code.ravel()]
    assert [r["J_m"] for r in rows] == [f"{v:.6f}" for v in flat_j]
    assert [r["pattern"] for r in rows] == list(pattern)


def test_axis_order_and_chunk_size_do_not_change_a_bit():
    grid = ["cl_max=1,2.25,4", "headwind_mps=0,1.5", "cd_max=0.5:2:5", "gust_mps=0,2"]
    fixed = ["gust_time_s=0.9", "gust_length_s=0.7"]
    a = sweep_nd(grid, fixed, chunk_points=64)
    b = sweep_nd(grid, fixed, chunk_points=8)
    c = sweep_nd([grid[i] for i in (3, 2, 1, 0)], fixed, chunk_points=24)
    assert a.shape == (3, 2, 5, 2) and a.run["n_chunks"] < b.run["n_chunks"]
    for name, v in a.values.items():
        assert np.array_equal(v, b.values[name], equal_nan=True)
        assert np.array_equal(v, np.transpose(c.values[name], (3, 2, 1, 0)), equal_nan=True)
    assert np.array_equal(a.pattern_code, b.pattern_code)


def _hermite_misfit(traj, flight, n_frames, dt):
    t = traj.t
    xm = CubicHermiteSpline(t, traj.x, traj.vx)(flight.t[:n_frames] - flight.t[0])
    zm = CubicHermiteSpline(t, traj.z, traj.vz)(flight.t[:n_frames] - flight.t[0])
    r = np.concatenate([xm - flight.x[:n_frames], zm - flight.z[:n_frames]])
    return float(np.sqrt(np.mean(r * r)))


@pytest.mark.parametrize(
    "point",
    [
        dict(cl_max=2.25, cd_max=1.25, headwind_mps=1.5, gust_mps=2.0, gust_time_s=0.9, gust_length_s=0.7),
        dict(cl_max=4.0, cd_max=0.5, headwind_mps=-0.8, gust_mps=0.0, cd0=0.03, mass_kg=0.5, v0z_mps=0.3),
    ],
)
def test_a_windy_point_equals_the_cores_simulate(flight, point):
    lanes = {k: point[k] for k in ("cl_max", "cd_max")}
    others = {k: v for k, v in point.items() if k not in lanes}
    r = sweep_nd({k: [v] for k, v in lanes.items()}, others)
    plan = plan_sweep({k: [v] for k, v in lanes.items()}, others)
    d = plan.inputs.defaults
    f_l, f_d, wx = drive(
        plan.inputs,
        *(d[k] for k in ("alpha_stall_rad", "headwind_mps", "gust_mps", "gust_time_s", "gust_length_s")),
    )
    assert np.any(wx != 0.0)
    # the drive: the file's alpha turned by the wind, through the paper's coefficients
    turn = np.arctan2(plan.inputs.vz_mps, plan.inputs.vx_mps - wx) - plan.inputs.phi_rad
    assert np.allclose(f_l, PaperCoefficients(1.0, 1.0).cl(plan.inputs.alpha_rad - turn), rtol=0, atol=1e-15)
    from gull_env.core.params import GullParams

    params = GullParams(mass_kg=d["mass_kg"])
    traj = simulate(
        lambda t: plan.inputs.alpha_rad - turn,  # evaluated at the stage times
        PaperCoefficients(lanes["cl_max"], lanes["cd_max"], cd0=d["cd0"]),
        params,
        v0=(d["v0x_mps"], d["v0z_mps"]),
        duration=plan.inputs.duration_s,
        x0=d["x0_m"],
        z0=d["z0_m"],
        wind=lambda t: np.stack([wx, np.zeros_like(wx)], axis=1),
    )
    j = nearest_x_cost(traj.x, traj.z, flight.x, flight.z)
    assert r.J.item() == pytest.approx(j, rel=1e-10)
    assert r.pattern_code.item() == classify(traj.vx, traj.vz)
    ends = [traj.x[-1], traj.z[-1], traj.vx[-1], traj.vz[-1]]
    assert [r.values[k].item() for k in END] == pytest.approx(ends, rel=1e-10, abs=1e-12)
    misfit = _hermite_misfit(traj, flight, plan.inputs.n_misfit_frames, plan.inputs.dt_s)
    assert r.values["misfit_rms_m"].item() == pytest.approx(misfit, rel=1e-9)
    assert plan.inputs.n_misfit_frames == 90  # 1.5 s of the 91 frames (the last lies at 1.5015 s)


def test_the_least_misfit_finds_the_wind_of_a_synthetic_windy_flight():
    from gull_env.fit.synthetic import synthetic_flight

    flight, _ = synthetic_flight(1.9, 1.6, 0.8, 0.0, n_frames=61)  # flown in a 0.8 m/s headwind
    r = sweep_nd(["cl_max=1.5:2.3:5", "cd_max=1.2:2.0:5", "headwind_mps=0,0.4,0.8,1.2"], None, flight)
    best = r.best("misfit_rms_m")
    assert (best["cl_max"], best["cd_max"], best["headwind_mps"]) == (1.9, 1.6, 0.8)
    assert best["misfit_rms_m"] < 1e-4  # the drive alpha_air reproduces the flight (10 um)
    assert np.sort(r.values["misfit_rms_m"].ravel())[1] > 50 * best["misfit_rms_m"]


def test_the_wind_moves_the_patterns():
    r = sweep_nd(["cl_max=0:10:11", "cd_max=0:10:11", "headwind_mps=0,3"])
    still, windy = r.pattern_code[..., 0], r.pattern_code[..., 1]
    assert (still != windy).sum() > 5  # a headwind adds lift: more points rise or loop
    assert (windy >= still).mean() > 0.95


def test_a_diverged_trajectory_is_not_finite_and_never_the_best(tmp_path):
    r = sweep_nd(["cl_max=1,1e6,1e30"], ["cd_max=1"])
    assert list(r.pattern_code) == [0, 3, 3] and r.pattern_counts()["not_finite"] == 2
    assert np.isfinite(r.J[0]) and np.isnan(r.J[1:]).all() and np.isnan(r.values["misfit_rms_m"][1:]).all()
    assert r.best() == {"cl_max": 1.0, "J_m": r.J[0]}
    from gull_env.scale.dataset import write_outputs

    write_outputs(tmp_path / "d", r)  # strict JSON: no NaN in sweep.json
    assert json.loads((tmp_path / "d" / "sweep.json").read_text())["n_not_finite"] == 2


@pytest.mark.parametrize(
    "grid, match",
    [
        (["cl_mx=0:1:3"], r"--grid cl_mx=0:1:3: unknown parameter 'cl_mx'; did you mean 'cl_max'\?"),
        (["headwind=0:1:3"], r"did you mean 'headwind_mps'"),
        (["cl_max=0:ten:3"], r"--grid cl_max=0:ten:3: stop 'ten' is not a number"),
        (["cl_max=0:1:x"], r"the count N 'x' is not an integer"),
        (["cl_max=0:1:0"], r"--grid cl_max=0:1:0: the count N must be >= 1, got 0"),
        (["cl_max=0:1:-2"], r"must be >= 1"),
        (["cl_max=0:1"], r"expected NAME=A:B:N"),
        (["cl_max=0:1:3", "cl_max=1:2:3"], r"cl_max is already an axis"),
        (["cl_max=-1:1:3"], r"cl_max must be finite and in \[0, inf\]"),
        (["gust_length_s=0:1:3"], r"gust_length_s must be finite and in \(0, inf\] s, got 0"),
        (["cl_max"], r"--grid cl_max: expected NAME=A:B:N"),
        (["cl_max=1,1"], r"the values of cl_max repeat"),
    ],
)
def test_a_bad_grid_is_one_clear_error(grid, match):
    with pytest.raises(ValueError, match=match):
        parse_grid(grid)


def test_a_bad_fixed_is_one_clear_error():
    axes = parse_grid(["cl_max=0:1:3"])
    with pytest.raises(ValueError, match="--fixed cl_max=1: cl_max is an axis"):
        parse_fixed(["cl_max=1"], axes)
    with pytest.raises(ValueError, match="--fixed cd_max=1: cd_max is fixed twice"):
        parse_fixed(["cd_max=1", "cd_max=1"], axes)
    with pytest.raises(ValueError, match="'gust_tme_s'; did you mean 'gust_time_s'"):
        parse_fixed(["gust_tme_s=1"], axes)


def test_the_command_writes_its_outputs_whole_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "s"
    argv = ["sweep", "--grid", "cd_max=0.5:2:4", "--grid", "cl_max=1:3:3", "--out", str(out), "--no-progress"]
    assert main(argv) == 0
    assert sorted(p.name for p in out.iterdir()) == ["sweep.csv", "sweep.json", "sweep.nc"]
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["axes"]["cd_max"] == [0.5, 1.0, 1.5, 2.0] and summary["n_points"] == 12
    assert summary["flight"]["flight_is_reconstruction"] is True
    with (out / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 12 and list(rows[0])[:3] == ["cd_max", "cl_max", "pattern"]
    import xarray as xr

    ds = xr.open_dataset(out / "sweep.nc", engine="scipy")
    assert ds["J_m"].dims == ("cd_max", "cl_max")
    assert ds["pattern"].attrs["flag_meanings"].split() == [
        "falling",
        "up_and_down",
        "somersault",
        "not_finite",
    ]
    assert float(ds["J_m"].sel(cd_max=1.0, cl_max=2.0)) == float(
        next(r["J_m"] for r in rows if r["cd_max"] == "1.0" and r["cl_max"] == "2.0")
    )
    ds.close()
    capsys.readouterr()
    assert main(argv) == 2
    assert "holds earlier output" in capsys.readouterr().err
    assert main([*argv, "--grid", "headwind_mps=0,1", "--force"]) == 0  # 3-D: no CSV
    assert sorted(p.name for p in out.iterdir()) == ["sweep.json", "sweep.nc"]


def test_sweep_plot_draws_a_slice(tmp_path, capsys):
    out = tmp_path / "s"
    grid = ["--grid", "cl_max=0:10:6", "--grid", "cd_max=0:10:6", "--grid", "headwind_mps=0,1"]
    assert main(["sweep", *grid, "--out", str(out), "--no-progress"]) == 0
    plot = ["sweep", "plot", str(out), "--x", "cd_max", "--y", "cl_max"]
    assert main([*plot, "--at", "headwind_mps=1.0"]) == 0
    png = out / "slice_pattern_cl_max_vs_cd_max_at_headwind_mps=1.0.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (
        main([*plot, "--at", "headwind_mps=1.0", "--var", "misfit_rms_m", "--out", str(tmp_path / "m.png")])
        == 0
    )
    capsys.readouterr()
    assert main([*plot, "--at", "headwind_mps=1.0"]) == 2  # exists
    assert "exists; pass --force" in capsys.readouterr().err
    assert main(plot) == 2
    assert "give headwind_mps=V" in capsys.readouterr().err
    assert main([*plot, "--at", "headwind_mps=0.5"]) == 2
    assert "not a value of the grid; the nearest is" in capsys.readouterr().err
    assert main(["sweep", "plot", str(out), "--x", "gust_mps", "--y", "cl_max"]) == 2
    assert "--x gust_mps: not an axis" in capsys.readouterr().err
