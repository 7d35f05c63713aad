"""Readers and writers of the field pipeline (gull_env.field.track_files)."""

import numpy as np
import pytest

from gull_env.field import dlt_project
from gull_env.field.track_files import (
    check_same_frames,
    flip_y,
    read_dlt_coefficients,
    read_dltdv_xypts,
    read_umatracker,
    write_dlt_coefficients,
    write_dltdv_xypts,
    write_umatracker,
)

UMA = """position,x0,y0,x1,y1
0,100.5,200.25,110,210
1,101.5,201.25,nan,nan
2,102.5,202.25,112,212
"""

XYPTS = """pt1_cam1_X,pt1_cam1_Y,pt1_cam2_X,pt1_cam2_Y,pt2_cam1_X,pt2_cam1_Y,pt2_cam2_X,pt2_cam2_Y
10,20,30,40,50,60,70,80
NaN,NaN,31,41,,,71,81
"""

COEFS = "\n".join(f"{i + 1}.5,{-(i + 1)}e-3" for i in range(11)) + "\n"


def write(tmp_path, text, name):
    p = tmp_path / name
    p.write_text(text)
    return p


# --------------------------------------------------------------------------- UMATracker


def test_umatracker_golden_file(tmp_path):
    track = read_umatracker(write(tmp_path, UMA, "A-position.csv"), y_origin="top", image_height=1080)
    assert track.frames.tolist() == [0, 1, 2] and track.lines.tolist() == [2, 3, 4]
    assert track.uv.shape == (3, 2, 2) and track.n_points == 2
    assert track.uv[0, 0].tolist() == [100.5, 1080 - 200.25]  # top-left file -> bottom-left pixels
    assert track.uv[2, 1].tolist() == [112.0, 1080 - 212.0]
    assert np.isnan(track.uv[1, 1]).all() and np.isfinite(track.uv[1, 0]).all()
    same = read_umatracker(tmp_path / "A-position.csv", y_origin="bottom")
    assert same.uv[0, 0].tolist() == [100.5, 200.25]


def test_umatracker_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    uv = rng.uniform(0, 1000, size=(6, 3, 2))
    uv[2, 1] = np.nan
    frames = np.arange(40, 46)
    path = write_umatracker(tmp_path / "cam-position.csv", frames, uv, image_height=720)
    assert path.read_text().splitlines()[0] == "position,x0,y0,x1,y1,x2,y2"
    back = read_umatracker(path, image_height=720)
    np.testing.assert_array_equal(back.frames, frames)
    np.testing.assert_allclose(back.uv, uv, rtol=0, atol=1e-12, equal_nan=True)
    with pytest.raises(FileExistsError, match="exists"):
        write_umatracker(path, frames, uv)


@pytest.mark.parametrize(
    "text, message",
    [
        ("frame,x0,y0\n0,1,2\n", r"line 1: header must be 'position,x0,y0"),
        ("position,x0,y0,x1\n0,1,2,3\n", r"line 1: header must be"),
        ("position,x1,y1\n0,1,2\n", r"line 1: header must be"),
        ("position,x0,y0\n0,1,2\n1,abc,3\n", r"line 3, column 'x0': 'abc' is not a number"),
        (
            "position,x0,y0\n0,1,2\n\n1.5,1,3\n",
            r"line 4, column 'position': frame index '1.5' is not an integer",
        ),
        ("position,x0,y0\n0,1,2\n1,inf,3\n", r"line 3, column 'x0': 'inf' is not finite"),
        ("position,x0,y0\n0,1,2\n2,1,2\n1,1,2\n", r"line 4: frame 1 does not follow frame 2"),
        ("position,x0,y0\n0,1,2\n1,1\n", r"line 3 has 2 cells, the header has 3"),
        ("position,x0,y0\n", r"no data rows"),
        ("", r"empty file"),
    ],
)
def test_malformed_umatracker_names_file_and_line(tmp_path, text, message):
    path = write(tmp_path, text, "bad-position.csv")
    with pytest.raises(ValueError, match=message) as err:
        read_umatracker(path)
    assert str(path) in str(err.value)


def test_mismatched_frame_counts_between_cameras(tmp_path):
    a = read_umatracker(write(tmp_path, UMA, "A-position.csv"))
    b = read_umatracker(write(tmp_path, UMA + "3,1,2,3,4\n", "B-position.csv"))
    expected = (
        r"B-position.csv: line 5: frame 3 is not in .*A-position.csv \(mismatched frame counts: 4 vs 3\)"
    )
    for order in ((a, b), (b, a)):  # whichever comes first, the longer file's extra line is named
        with pytest.raises(ValueError, match=expected):
            check_same_frames(*order)
    shifted = read_umatracker(
        write(tmp_path, UMA.replace("\n1,", "\n5,").replace("\n2,", "\n6,"), "C-position.csv")
    )
    with pytest.raises(
        ValueError, match=r"C-position.csv: line 3: frame 5, but line 3 of .*A-position.csv is frame 1"
    ):
        check_same_frames(a, shifted)
    check_same_frames(a, a)  # same frames: fine


def test_convention_arguments_are_checked(tmp_path):
    path = write(tmp_path, UMA, "A-position.csv")
    with pytest.raises(ValueError, match="y_origin must be 'top' or 'bottom'"):
        read_umatracker(path, y_origin="upper")
    with pytest.raises(ValueError, match="image_height must be > 0"):
        read_umatracker(path, image_height=0)
    assert flip_y([[3.0, 10.0]], 100).tolist() == [[3.0, 90.0]]


# --------------------------------------------------------------------------- DLTdv


def test_dltdv_xypts_golden_file(tmp_path):
    track = read_dltdv_xypts(write(tmp_path, XYPTS, "trial1xypts.csv"))
    assert track.uv.shape == (2, 2, 2, 2)  # (cameras, frames, points, 2)
    assert track.frames.tolist() == [0, 1] and track.lines.tolist() == [2, 3]
    assert track.uv[0, 0, 0].tolist() == [10, 20]  # pt1, cam1
    assert track.uv[1, 0, 0].tolist() == [30, 40]  # pt1, cam2
    assert track.uv[0, 0, 1].tolist() == [50, 60]  # pt2, cam1
    assert track.uv[1, 1, 1].tolist() == [71, 81]  # pt2, cam2, frame 1
    assert np.isnan(track.uv[0, 1, 0]).all() and np.isnan(track.uv[0, 1, 1]).all()  # NaN and empty cells
    top = read_dltdv_xypts(tmp_path / "trial1xypts.csv", y_origin="top", image_height=1000)
    assert top.uv[0, 0, 0].tolist() == [10, 980]


def test_dltdv_xypts_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    uv = rng.uniform(0, 1900, size=(3, 5, 2, 2))
    uv[1, 2, 0] = np.nan
    path = write_dltdv_xypts(tmp_path / "xypts.csv", uv)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:6] == ["pt1_cam1_X", "pt1_cam1_Y", "pt1_cam2_X", "pt1_cam2_Y", "pt1_cam3_X", "pt1_cam3_Y"]
    assert header[6] == "pt2_cam1_X" and len(header) == 12
    np.testing.assert_allclose(read_dltdv_xypts(path).uv, uv, rtol=0, atol=1e-12, equal_nan=True)


@pytest.mark.parametrize(
    "text, message",
    [
        ("pt1_cam1_X,pt1_cam1_Y,frame\n1,2,3\n", r"line 1: header must be DLTdv's .*got cell 'frame'"),
        ("pt1_cam1_X,pt1_cam1_Y,pt2_cam1_X,pt1_cam2_Y\n1,2,3,4\n", r"line 1: header must list"),
        ("pt1_cam1_X,pt1_cam1_Y\n1,2\n1,two\n", r"line 3, column 'pt1_cam1_Y': 'two' is not a number"),
        ("pt1_cam1_X,pt1_cam1_Y\n1,2,3\n", r"line 2 has 3 cells, the header has 2"),
    ],
)
def test_malformed_xypts_names_file_and_line(tmp_path, text, message):
    path = write(tmp_path, text, "badxypts.csv")
    with pytest.raises(ValueError, match=message) as err:
        read_dltdv_xypts(path)
    assert str(path) in str(err.value)


# --------------------------------------------------------------------------- DLT coefficients


def test_dlt_coefficients_golden_file(tmp_path):
    Ls = read_dlt_coefficients(write(tmp_path, COEFS, "cal_dltCoefs.csv"))
    assert Ls.shape == (2, 11)  # one row per camera
    assert Ls[0].tolist() == [i + 1.5 for i in range(11)]
    assert Ls[1, 10] == -11e-3


def test_dlt_coefficients_round_trip(tmp_path):
    from rig import make_rig

    rig = make_rig()
    path = write_dlt_coefficients(tmp_path / "coefs.csv", rig.L)
    text = path.read_text().splitlines()
    assert len(text) == 11 and all(len(line.split(",")) == 2 for line in text)
    Ls = read_dlt_coefficients(path)
    np.testing.assert_array_equal(Ls, rig.L)
    X = rig.points[0, :3]
    np.testing.assert_allclose(dlt_project(Ls[1], X), dlt_project(rig.L[1], X))


@pytest.mark.parametrize(
    "text, message",
    [
        ("\n".join(["1,2"] * 10) + "\n", r"has 10 rows of coefficients, need 11"),
        ("\n".join(["1,2"] * 12) + "\n", r"line 12: more than 11 rows"),
        ("L,cam1\n" + "\n".join(["1,2"] * 11), r"line 1, camera 1: 'L' is not a number"),
        ("\n".join(["1,2"] * 5 + ["1"] + ["1,2"] * 5), r"line 6 has 1 cells, line 1 has 2"),
        (
            "\n".join(["1,2"] * 5 + ["1,nan"] + ["1,2"] * 5),
            r"line 6, camera 2: coefficient 'nan' is not finite",
        ),
    ],
)
def test_malformed_dlt_coefficients_name_file_and_line(tmp_path, text, message):
    path = write(tmp_path, text, "coefs.csv")
    with pytest.raises(ValueError, match=message) as err:
        read_dlt_coefficients(path)
    assert str(path) in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        read_dlt_coefficients(tmp_path / "nope.csv")
