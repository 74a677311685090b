import math

import numpy as np
import pytest

from facecast.errors import InputFileError
from facecast.formats import read_frames
from facecast.formats.framecsv import write_frames_csv
from facecast.formats.llfcsv import is_take_header, timecode_seconds
from facecast.frames import FrameBatch
from facecast.sources.livelinkface import pose_from_angles

LLF_EXCERPT = "llf_take_alex_rom_3_excerpt60.csv"


def write(tmp_path, text, name="in.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_generic_csv_any_order_missing_channels_are_zero(tmp_path):
    p = write(tmp_path, "jawOpen,time,tracked,mouthSmileLeft\n0.5,0.0,1,0.25\n0.25,0.5,0,0\n")
    b = read_frames(p)
    assert b.schema.id == "arkit52" and len(b) == 2
    np.testing.assert_array_equal(b.time, [0.0, 0.5])
    np.testing.assert_array_equal(b.tracked, [True, False])
    assert b.column("jawOpen").tolist() == [0.5, 0.25]
    assert b.column("browInnerUp").tolist() == [0.0, 0.0]


def test_generic_csv_with_bom_crlf_and_blank_lines(tmp_path):
    p = tmp_path / "bom.csv"
    p.write_bytes(b"\xef\xbb\xbftime,EyeBlink_L\r\n\r\n0,1\r\n0.04,0.5\r\n\r\n")
    b = read_frames(p)
    assert b.schema.id == "faceshift51" and b.column("EyeBlink_L").tolist() == [1.0, 0.5]


def test_generic_csv_round_trips_with_pose(tmp_path):
    rng = np.random.default_rng(0)
    q = rng.normal(size=(5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    b = FrameBatch(
        time=np.arange(5) / 30, weights=rng.random((5, 51)), schema="faceshift51",
        tracked=[1, 1, 0, 1, 1], head_rotation=q, eyes=rng.uniform(-9, 9, (5, 4)),
    )  # fmt: skip
    again = read_frames(write_frames_csv(b, tmp_path / "rt.csv"))
    np.testing.assert_array_equal(again.weights, b.weights)
    np.testing.assert_allclose(again.head_rotation, b.head_rotation, atol=1e-8)
    np.testing.assert_allclose(again.eyes, b.eyes, atol=1e-7)
    np.testing.assert_array_equal(again.tracked, b.tracked)


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("", "in.csv: empty file (no header row)"),
        ("\n\n", "in.csv: empty file (no header row)"),
        ("time,jawOpen\n", "in.csv, row 1: no data rows after the header"),
        ("jawOpen,mouthClose\n0.1,0.2\n", "in.csv, row 1: no 'time' column"),
        (
            "time,jawOpen,wiggle\n0,0.1,0\n",
            "in.csv, row 1, column 'wiggle': unknown channel column",
        ),
        (
            "time,jawOpen\n0,0.1\n0.1,abc\n",
            "in.csv, row 3, column 'jawOpen': 'abc' is not a number",
        ),
        ("time,jawOpen\n0,0.1\n0.1,\n", "in.csv, row 3, column 'jawOpen': empty cell"),
        ("time,jawOpen\n0,nan\n", "in.csv, row 2, column 'jawOpen': 'nan' is not a finite number"),
        (
            "time,jawOpen\n0,0\ninf,0\n",
            "in.csv, row 3, column 'time': 'inf' is not a finite number",
        ),
        ("time,jawOpen\n0,0.1\n0.1\n", "in.csv, row 3: has 1 cells, the header has 2"),
        (
            "time,tracked,jawOpen\n0,2,0.1\n",
            "in.csv, row 2, column 'tracked': tracked must be 0 or 1",
        ),
        ("time,jawOpen\n1,0\n0.5,0\n", "in.csv, row 3, column 'time': time goes backwards"),
        ("time,jawOpen,jawopen\n0,0,0\n", "in.csv, row 1, column 'jawopen': column appears twice"),
        ("time,jawOpen,EyeBlink_L\n0,0,0\n", "in.csv, row 1: channel columns mix schemas"),
        (
            "time,head_qw,jawOpen\n0,1,0\n",
            "in.csv, row 1, column 'head_qw': pose columns come as a group",
        ),
    ],
)
def test_bad_generic_csv_gets_one_clear_line(tmp_path, text, expect):
    p = write(tmp_path, text)
    with pytest.raises(InputFileError) as e:
        read_frames(p)
    msg = str(e.value)
    assert msg.startswith(str(p)) and expect.split("in.csv", 1)[1] in msg
    assert "\n" not in msg


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(InputFileError, match="no such file"):
        read_frames(tmp_path / "nope.csv")
    with pytest.raises(InputFileError, match="not a file"):
        read_frames(tmp_path)
    bad = tmp_path / "latin1.csv"
    bad.write_bytes(b"time,jawOpen\n0,\xff\n")
    with pytest.raises(InputFileError, match="not UTF-8"):
        read_frames(bad)


def test_timecode_and_header_detection():
    assert timecode_seconds("13:13:04:31.652") == pytest.approx(
        13 * 3600 + 13 * 60 + 4 + 31.652 / 60
    )
    assert timecode_seconds("00:00:01:00") == 1.0
    for bad in ("13:13:04", "1:2:3:x", "00:61:00:00", "00:00:00:60"):
        with pytest.raises(ValueError):
            timecode_seconds(bad)
    assert is_take_header(["Timecode", "BlendShapeCount", "EyeBlinkLeft"])
    assert is_take_header(["timecode", "BlendshapeCount", "EyeBlinkLeft"])
    assert not is_take_header(["time", "EyeBlinkLeft"])


def test_pose_from_angles_yaw_is_about_up():
    v = np.zeros((1, 61))
    v[0, 52] = math.pi / 2  # HeadYaw
    v[0, 56] = math.radians(10)  # LeftEyePitch
    head, eyes = pose_from_angles(v)
    np.testing.assert_allclose(
        head[0], [math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0], atol=1e-12
    )
    np.testing.assert_allclose(eyes[0], [10, 0, 0, 0], atol=1e-12)


HEADER = "Timecode,BlendshapeCount,EyeBlinkLeft,JawLeft,JawRight,JawOpen,HeadYaw,LeftEyePitch\n"


def test_small_take_csv_maps_by_name_and_skips_short_rows(tmp_path):
    p = write(
        tmp_path,
        HEADER
        + "00:00:01:00.000,61,1.0,0.2,0.0,0.5,0.1,0.05\n"
        + "00:00:01:02.001,61,0.5,0.0,0.3,0.25,0.0,0.0\n"
        + "00:00:01:04.0",
    )
    b = read_frames(p)
    assert b.schema.id == "livelinkface61" and len(b) == 2
    assert b.time[1] == pytest.approx(2.001 / 60)
    assert b.column("JawLeft").tolist() == pytest.approx([0.2, 0.0])
    assert b.column("JawRight").tolist() == pytest.approx([0.0, 0.3])
    assert b.source["start_timecode"] == "00:00:01:00.000"
    assert b.eyes[0, 0] == pytest.approx(math.degrees(0.05), rel=1e-6)


@pytest.mark.parametrize(
    ("rows", "expect"),
    [
        (
            "00:00:01:xx,61,0,0,0,0,0,0\n",
            "row 2, column 'Timecode': '00:00:01:xx' is not a timecode",
        ),
        ("00:00:01:00,61,0,0,zz,0,0,0\n", "row 2, column 'JawRight': 'zz' is not a number"),
        (
            "00:00:02:00,61,0,0,0,0,0,0\n00:00:01:00,61,0,0,0,0,0,0\n",
            "row 3, column 'Timecode': timecode goes backwards",
        ),
    ],
)
def test_bad_take_csv(tmp_path, rows, expect):
    p = write(tmp_path, HEADER + rows)
    with pytest.raises(InputFileError, match=expect):
        read_frames(p)


def test_take_csv_unknown_column(tmp_path):
    p = write(tmp_path, "Timecode,BlendShapeCount,EyeBlinkLeft,Sparkle\n00:00:00:00,61,0,0\n")
    with pytest.raises(InputFileError, match="column 'Sparkle': not a Live Link Face channel"):
        read_frames(p)


def test_real_live_link_face_take(testdata):
    b = read_frames(testdata / LLF_EXCERPT)
    assert b.schema.id == "livelinkface61" and len(b) == 60
    # FF advances by 2 per row on a 60 fps timecode: about 1/30 s per frame
    assert np.diff(b.time).mean() == pytest.approx(1 / 30, abs=2e-4)
    assert b.source["start_timecode"] == "13:13:04:31.652"
    assert b.column("EyeBlinkLeft")[0] == pytest.approx(0.1236470118)
    # the CSV's JawRight column comes before JawLeft; values land by name
    assert b.column("JawRight")[0] == pytest.approx(0.0185036063)
    assert b.column("JawLeft")[0] == 0.0
    np.testing.assert_array_equal(b.head_rotation[:, 0], 1.0)  # head streaming was off
    assert np.abs(b.eyes).max() > 1.0  # eye rotation present, in degrees
