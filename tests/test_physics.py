import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gull_env import GullParams, PaperCoefficients, simulate
from gull_env.core.physics import accel

P = GullParams()


def smooth_alpha(t):
    return math.pi / 8 + 0.3 * np.sin(3.0 * np.asarray(t))


def test_density_is_kg_per_m3_so_lift_can_beat_weight():
    assert P.rho_kgpm3 == 1.205
    v = 5.4
    lift_accel = P.k_per_m * v * v * 2.25  # C_l = 2.25 at stall
    assert lift_accel > P.g_mps2  # with g/m^3 it would be ~1000x smaller
    assert lift_accel / 1000 < 0.01 * P.g_mps2


def test_free_fall_is_exact():
    tr = simulate(0.3, PaperCoefficients(0.0, 0.0), v0=(5.3, -0.2), duration=1.5, dt=0.00015, x0=1.0, z0=2.0)
    t = tr.t
    np.testing.assert_allclose(tr.x, 1.0 + 5.3 * t, rtol=0, atol=1e-11)
    np.testing.assert_allclose(tr.z, 2.0 - 0.2 * t - 0.5 * P.g_mps2 * t * t, rtol=0, atol=1e-11)
    np.testing.assert_allclose(tr.vz, -0.2 - P.g_mps2 * t, rtol=0, atol=1e-11)
    assert tr.t.size == 10_001 and tr.t[-1] == pytest.approx(1.5)


def below_stall(t):
    # stays in (0, pi/8): the paper model's kink at the stall angle would cap the order
    return 0.2 + 0.1 * np.sin(3.0 * np.asarray(t))


def test_rk4_converges_at_fourth_order():
    c = PaperCoefficients(2.25, 1.25)
    ref = simulate(below_stall, c, duration=1.5, dt=1.5 / 24000)
    errs = []
    for n in (150, 300, 600):
        tr = simulate(below_stall, c, duration=1.5, dt=1.5 / n)
        errs.append(math.hypot(tr.x[-1] - ref.x[-1], tr.z[-1] - ref.z[-1]))
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(3.7 < o < 4.3 for o in orders), orders


def test_batch_equals_single_runs():
    models = [PaperCoefficients(2.25, 1.25), PaperCoefficients(9, 5), PaperCoefficients(0.5, 3, cd0=0.1)]
    batch = simulate(smooth_alpha, models, duration=0.6)
    for b, m in enumerate(models):
        one = simulate(smooth_alpha, m, duration=0.6)
        for name in ("x", "z", "vx", "vz"):
            np.testing.assert_array_equal(getattr(batch, name)[b], getattr(one, name))


def test_matches_dop853_within_a_micrometre():
    c = PaperCoefficients(2.25, 1.25)
    tr = simulate(smooth_alpha, c)

    def rhs(t, y):
        cl, cd = c.cl_cd(float(smooth_alpha(t)))
        ax, az = accel(y[2], y[3], 0.0, 0.0, cl, cd, P.k_per_m, P.g_mps2)
        return [y[2], y[3], ax, az]

    sol = solve_ivp(rhs, (0, 1.5), [0, 0, 5.3, -0.2], method="DOP853", rtol=1e-10, atol=1e-12)
    assert abs(sol.y[0, -1] - tr.x[-1]) < 1e-6
    assert abs(sol.y[1, -1] - tr.z[-1]) < 1e-6


def test_headwind_uses_air_relative_velocity():
    c = PaperCoefficients(2.25, 1.25)
    # flying at 5 m/s into a 5 m/s tailwind: no airspeed, so no aerodynamic force
    ax, az = accel(5.0, 0.0, 5.0, 0.0, 2.0, 1.0, P.k_per_m, P.g_mps2)
    assert ax == 0.0 and az == -P.g_mps2
    still = simulate(0.3, c, duration=0.6)
    head = simulate(0.3, c, duration=0.6, wind=(-1.0, 0.0))
    assert head.z[-1] > still.z[-1]  # more airspeed, more lift
    assert head.x[-1] < still.x[-1]  # and more drag


def test_bad_inputs_raise_clear_errors():
    c = PaperCoefficients()
    with pytest.raises(ValueError, match="whole number of steps"):
        simulate(0.3, c, duration=1.0, dt=0.3)
    with pytest.raises(ValueError, match="alpha.*not finite"):
        simulate(lambda t: np.where(np.asarray(t) > 0.2, np.nan, 0.3), c, duration=0.6)
    with pytest.raises(ValueError, match="dt"):
        simulate(0.3, c, dt=-1.0)
    with pytest.raises(ValueError, match="v0"):
        simulate(0.3, c, v0=(1.0,))
    with pytest.raises(ValueError, match="coefficients"):
        simulate(0.3, [])
