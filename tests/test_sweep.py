import numpy as np
import pytest

from gull_env import PaperCoefficients, load_reference_flight, simulate, sweep
from gull_env.paper.sweep import classify, nearest_x_cost


def brute_cost(xm, zm, xd, zd):
    k = np.argmin(np.abs(xm[None, :] - xd[:, None]), axis=1)
    return float(np.sum(np.abs(zd - zm[k])))


def test_cost_on_a_hand_made_case():
    xm = np.array([0.0, 1.0, 2.0, 3.0])
    zm = np.array([0.0, 1.0, 4.0, 9.0])
    xd = np.array([0.4, 2.6])
    zd = np.array([1.0, 5.0])
    # 0.4 is nearest x=0 (z 0), 2.6 nearest x=3 (z 9): J = 1 + 4
    assert nearest_x_cost(xm, zm, xd, zd) == pytest.approx(5.0)


def test_cost_uses_every_step_of_a_looping_path():
    # the path goes out to 3, back to 0.5 and out again: data x=0.6 is nearest the step at 0.5
    xm = np.array([0.0, 1.0, 3.0, 0.5, 2.0])
    zm = np.array([0.0, 0.0, 0.0, 7.0, 0.0])
    assert nearest_x_cost(xm, zm, np.array([0.6]), np.array([7.0])) == pytest.approx(0.0)


def test_cost_matches_brute_force_on_random_paths():
    rng = np.random.default_rng(3)
    for _ in range(50):
        xm = np.cumsum(rng.normal(0.2, 1.0, size=rng.integers(2, 400)))
        zm = rng.normal(size=xm.size)
        xd = rng.uniform(xm.min() - 1, xm.max() + 1, size=rng.integers(1, 30))
        zd = rng.normal(size=xd.size)
        assert nearest_x_cost(xm, zm, xd, zd) == pytest.approx(brute_cost(xm, zm, xd, zd), rel=1e-12)


def test_classify_precedence():
    assert classify(np.array([1.0, -0.1, 1.0]), np.array([1.0, 1.0, 1.0])) == 2  # somersault wins
    assert classify(np.array([1.0, 0.0]), np.array([-1.0, 0.5])) == 1  # v_x' >= 0 and one v_z > 0
    assert classify(np.array([1.0, 1.0]), np.array([-1.0, 0.0])) == 0  # never rises


@pytest.fixture(scope="module")
def reference_sweep():
    return sweep(load_reference_flight(), v0=(5.3, -0.2))


def test_paper_grid_and_best_fit(reference_sweep):
    r = reference_sweep
    assert r.J.shape == (41, 41) and r.pattern.shape == (41, 41)
    assert r.cl_max[0] == 0 and r.cl_max[-1] == 10 and r.cd_max[1] == 0.25
    assert r.best_fit == (2.25, 1.25)
    assert r.best_J == pytest.approx(r.J.min())


def test_paper_example_patterns(reference_sweep):
    assert reference_sweep.pattern_at(1, 5) == "falling"
    assert reference_sweep.pattern_at(5, 5) == "up_and_down"
    assert reference_sweep.pattern_at(9, 5) == "somersault"
    assert sum(reference_sweep.pattern_counts().values()) == 1681


def test_best_fit_flies_past_the_landing_point(reference_sweep):
    flight = load_reference_flight()
    i, j = 9, 5  # (2.25, 1.25)
    assert reference_sweep.final_state[i, j, 0] > flight.x[-1] + 0.1


def test_sweep_agrees_with_simulate_and_brute_force_cost(reference_sweep):
    flight = load_reference_flight()
    for i, j in [(9, 5), (20, 20), (36, 20), (4, 20)]:
        cl, cd = reference_sweep.cl_max[i], reference_sweep.cd_max[j]
        tr = simulate(
            flight.alpha_at, PaperCoefficients(cl, cd), v0=(5.3, -0.2), x0=flight.x[0], z0=flight.z[0]
        )
        assert reference_sweep.J[i, j] == pytest.approx(brute_cost(tr.x, tr.z, flight.x, flight.z), rel=1e-9)
        assert reference_sweep.pattern_code[i, j] == classify(tr.vx, tr.vz)
        np.testing.assert_allclose(
            reference_sweep.final_state[i, j],
            [tr.x[-1], tr.z[-1], tr.vx[-1], tr.vz[-1]],
            rtol=1e-12,
            atol=1e-12,
        )


def test_sweep_rejects_bad_grid():
    with pytest.raises(ValueError, match="cl_max"):
        sweep(load_reference_flight(), cl_max=[-1.0])
