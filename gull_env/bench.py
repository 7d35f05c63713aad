"""Benchmarks behind scripts/bench_*.py (measured, not asserted in tests)."""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from .coefficients import PaperCoefficients
from .flight import load_reference_flight
from .params import TABLE1_V0_MPS, GullParams
from .physics import accel, simulate
from .sweep import paper_grid, sweep


def _ivp_rhs(flight, model: PaperCoefficients, params: GullParams):
    k, g = params.k_per_m, params.g_mps2

    def rhs(t, y):
        cl, cd = model.cl_cd(float(flight.alpha_at(t)))
        ax, az = accel(y[2], y[3], 0.0, 0.0, cl, cd, k, g)
        return [y[2], y[3], ax, az]

    return rhs


def bench_sweep(repeats: int = 7, ivp_every: int = 1, ivp_method: str = "RK45", rtol: float = 1e-6, atol: float = 1e-9,
                reproduce_repeats: int = 3, progress: bool = True) -> dict:
    """Time the full sweep against scipy's solve_ivp over the same grid."""
    from scipy.integrate import solve_ivp
    from tqdm.auto import tqdm

    flight = load_reference_flight()
    params = GullParams()
    sweep(flight, v0=TABLE1_V0_MPS)  # load compiled kernels
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sweep(flight, v0=TABLE1_V0_MPS)
        times.append(time.perf_counter() - t0)
    sweep_median = statistics.median(times)

    grid = [(cl, cd) for cl in paper_grid() for cd in paper_grid()][::ivp_every]
    y0 = [flight.x[0], flight.z[0], *TABLE1_V0_MPS]
    t0 = time.perf_counter()
    for cl, cd in tqdm(grid, desc=f"solve_ivp {ivp_method}", disable=not progress):
        solve_ivp(_ivp_rhs(flight, PaperCoefficients(cl, cd), params), (0.0, 1.5), y0, method=ivp_method, rtol=rtol, atol=atol)
    ivp_total = (time.perf_counter() - t0) * (len(paper_grid()) ** 2 / len(grid))

    # accuracy at the best fit against a tight DOP853 solution
    model = PaperCoefficients(2.25, 1.25)
    ours = simulate(flight.alpha_at, model, params, v0=TABLE1_V0_MPS, x0=flight.x[0], z0=flight.z[0])
    ref = solve_ivp(_ivp_rhs(flight, model, params), (0.0, 1.5), y0, method="DOP853", rtol=1e-10, atol=1e-12)
    err = float(np.hypot(ref.y[0, -1] - ours.x[-1], ref.y[1, -1] - ours.z[-1]))

    rep = []
    for _ in range(reproduce_repeats):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "gull_env.cli", "reproduce", "--out", d, "--force", "--no-progress"],
                           check=True, capture_output=True)
            rep.append(time.perf_counter() - t0)
    return {
        "sweep_median_s": sweep_median, "sweep_runs_s": times,
        "solve_ivp_full_grid_s": ivp_total, "solve_ivp": f"{ivp_method} rtol={rtol:g} atol={atol:g}, every {ivp_every} grid point(s)",
        "speedup_vs_solve_ivp": ivp_total / sweep_median,
        "best_fit_end_error_vs_dop853_m": err,
        "reproduce_median_s": statistics.median(rep), "reproduce_runs_s": rep,
    }
