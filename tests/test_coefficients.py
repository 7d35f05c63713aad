import math

import numpy as np
import pytest

from gull_env import FlatPlateCoefficients, PaperCoefficients, make_coefficients

PAPER = PaperCoefficients(2.25, 1.25)


def test_lift_peaks_at_stall_angle_with_cl_max():
    a = np.linspace(0, math.pi / 2, 2001)
    cl = PAPER.cl(a)
    assert PAPER.cl(math.pi / 8) == pytest.approx(2.25, abs=1e-12)
    assert abs(a[np.argmax(cl)] - math.pi / 8) < 1e-3
    assert cl.max() <= 2.25 + 1e-12
    assert PAPER.cl(0.0) == 0.0 and abs(PAPER.cl(math.pi / 2)) < 1e-12


def test_piecewise_formula_values():
    a_s = math.pi / 8
    for a in (0.1, 0.3, 0.5, 1.0, 1.5):
        cl, cd = PAPER.cl_cd(a)
        want = 2.25 * a / a_s if a <= a_s else 2.25 * (math.pi / 2 - a) / (math.pi / 2 - a_s)
        assert cl == pytest.approx(want, rel=1e-12)
        assert cd == pytest.approx(1.25 * a / (math.pi / 2), rel=1e-12)


def test_drag_is_monotone_on_quarter_turn():
    cd = PAPER.cd(np.linspace(0, math.pi / 2, 5001))
    assert np.all(np.diff(cd) > 0)
    assert cd[-1] == pytest.approx(1.25)


@pytest.mark.parametrize("model", [PAPER, FlatPlateCoefficients(cd0=0.02), PaperCoefficients(9, 5, cd0=0.1)])
def test_continuous_and_finite_everywhere(model):
    a = np.linspace(-4 * math.pi, 4 * math.pi, 400_001)
    cl, cd = model.cl_cd(a)
    assert np.all(np.isfinite(cl)) and np.all(np.isfinite(cd))
    step = a[1] - a[0]
    # steepest slope [1/rad]: C_l_max / alpha_s for the paper model, 2 for the flat plate
    slope = max(
        getattr(model, "cl_max", 0.0) / (math.pi / 8), getattr(model, "cd_max", 0.0) / (math.pi / 2), 2.0
    )
    assert np.max(np.abs(np.diff(cl))) <= 1.001 * slope * step
    assert np.max(np.abs(np.diff(cd))) <= 1.001 * slope * step


@pytest.mark.parametrize("model", [PAPER, FlatPlateCoefficients()])
def test_flat_plate_symmetries(model):
    a = np.linspace(-math.pi, math.pi, 1001)
    cl, cd = model.cl_cd(a)
    cl_neg, cd_neg = model.cl_cd(-a)
    np.testing.assert_allclose(cl_neg, -cl, atol=1e-12)
    np.testing.assert_allclose(cd_neg, cd, atol=1e-12)
    back = np.linspace(math.pi / 2, math.pi, 501)
    cl_b, cd_b = model.cl_cd(back)
    cl_f, cd_f = model.cl_cd(math.pi - back)
    np.testing.assert_allclose(cl_b, -cl_f, atol=1e-12)
    np.testing.assert_allclose(cd_b, cd_f, atol=1e-12)
    cl_w, cd_w = model.cl_cd(a + 6 * math.pi)
    np.testing.assert_allclose(cl_w, cl, atol=1e-9)
    np.testing.assert_allclose(cd_w, cd, atol=1e-9)


def test_flat_plate_formula_and_parasitic_drag():
    m = FlatPlateCoefficients(cd0=0.05)
    for a in (-2.0, 0.3, 1.2):
        cl, cd = m.cl_cd(a)
        assert cl == pytest.approx(2 * math.sin(a) * math.cos(a), abs=1e-12)
        assert cd == pytest.approx(2 * math.sin(a) ** 2 + 0.05, abs=1e-12)
    assert PaperCoefficients(2, 1, cd0=0.03).cd(0.0) == pytest.approx(0.03)
    assert PaperCoefficients().cd0 == 0.0


def test_bad_arguments_name_the_field():
    with pytest.raises(ValueError, match="cl_max"):
        PaperCoefficients(cl_max=-1)
    with pytest.raises(ValueError, match="cd_max"):
        PaperCoefficients(cd_max=float("nan"))
    with pytest.raises(ValueError, match="alpha_stall_rad"):
        PaperCoefficients(alpha_stall_rad=2.0)
    with pytest.raises(ValueError, match="coefficients"):
        make_coefficients("wing")
    with pytest.raises(ValueError, match="alpha must be finite"):
        PAPER.cl_cd([0.1, float("nan")])
