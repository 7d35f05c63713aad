import math

import numpy as np
import pytest

from gull_env import load_flight, load_reference_flight, save_flight
from gull_env.core.flight import REFERENCE_FLIGHT_PATH

GOOD = """# my flight
t,x,z,theta,phi,alpha
0.0,0.0,1.0,0.3,-0.05,0.35
0.1,0.5,0.99,0.3,-0.05,0.35
0.2,1.0,0.97,0.3,-0.05,0.35
0.3,1.5,0.94,0.4,-0.06,0.46
"""


def write(tmp_path, text, name="flight.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_loads_user_flight_in_reference_schema(tmp_path):
    f = load_flight(write(tmp_path, GOOD))
    assert f.n_frames == 4 and f.comments == ("my flight",)
    np.testing.assert_array_equal(f.x, [0.0, 0.5, 1.0, 1.5])
    assert f.alpha_at(0.05) == pytest.approx(0.35, abs=0.05)
    assert not f.is_reconstruction


def test_extra_columns_and_any_order_are_accepted(tmp_path):
    text = "alpha,z,x,t,phi,theta,note\n" + "\n".join(
        f"0.3,{1 - i * 0.01},{i * 0.5},{i * 0.1},0,0.3,{i}" for i in range(5)
    )
    f = load_flight(write(tmp_path, text))
    assert f.t[-1] == pytest.approx(0.4) and f.z[1] == pytest.approx(0.99)


@pytest.mark.parametrize(
    "text, message",
    [
        (GOOD.replace("theta,", ""), r"missing column\(s\) theta"),
        (GOOD.replace("0.99,0.3", "nan,0.3"), r"column 'z' is not finite .* line 4"),
        (GOOD.replace("0.2,1.0", "0.1,1.0"), r"'t' is not strictly increasing at line 5"),
        ("t,x,z,theta,phi,alpha\n0,0,0,0,0,0\n1,1,1,0,0,0\n2,2,2,0,0,0\n", r"at least 4 frames, found 3"),
        (GOOD.replace("0.5,0.99", "0.5,abc"), r"line 4, column 'z': 'abc' is not a number"),
        (GOOD.replace("0.1,0.5,0.99,0.3,-0.05,0.35", "0.1,0.5,0.99"), r"line 4 has 3 cells"),
        ("# only a comment\n", r"no header row"),
    ],
)
def test_bad_files_raise_value_error_naming_file_and_problem(tmp_path, text, message):
    p = write(tmp_path, text)
    with pytest.raises(ValueError, match=message) as err:
        load_flight(p)
    assert str(p) in str(err.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.csv"):
        load_flight(tmp_path / "nope.csv")


def test_save_round_trip_and_no_silent_overwrite(tmp_path):
    ref = load_reference_flight()
    p = save_flight(tmp_path / "copy.csv", ref)
    back = load_flight(p)
    for c in ("t", "x", "z", "theta", "phi", "alpha"):
        np.testing.assert_array_equal(getattr(back, c), getattr(ref, c))
    assert back.is_reconstruction
    with pytest.raises(FileExistsError, match="overwrite"):
        save_flight(p, ref)
    save_flight(p, ref, overwrite=True)


def test_reference_flight_agrees_with_the_paper():
    f = load_reference_flight()
    assert f.is_reconstruction
    assert "RECONSTRUCTION" in REFERENCE_FLIGHT_PATH.read_text().splitlines()[0]
    # 59.94 fps from t = 0 to 1.50 s
    np.testing.assert_allclose(np.diff(f.t), 1 / 59.94, rtol=1e-9)
    assert f.t[0] == 0.0 and f.t[-1] == pytest.approx(1.50, abs=0.002)
    # initial velocity of Table 1, from the frames themselves
    vx0, vz0 = f.v0
    assert vx0 == pytest.approx(5.3, abs=0.01) and vz0 == pytest.approx(-0.2, abs=0.01)
    # alpha around pi/8 until 0.73 s, then a sharp rise
    early = f.alpha[f.t <= 0.73]
    assert abs(early.mean() - math.pi / 8) <= 0.06
    late = f.alpha[f.t >= 1.2]
    assert late.min() > early.max() + 0.3
    # columns are consistent: alpha = theta - phi (Eq. 3)
    np.testing.assert_allclose(f.alpha, f.theta - f.phi, atol=1e-12)
