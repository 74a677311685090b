import numpy as np
import pytest

from facecast.channels import (
    conversion_matrix,
    conversion_pairs,
    detect_schema,
    get_schema,
    schema_ids,
)
from facecast.errors import SchemaError


def test_schema_sizes_and_anchor_positions():
    sizes = {s: len(get_schema(s)) for s in schema_ids()}
    assert sizes == {
        "faceshift48": 48,
        "faceshift51": 51,
        "arkit52": 52,
        "mediapipe52": 52,
        "livelinkface61": 61,
        "openseeface16": 16,
    }
    fs48, fs51 = get_schema("faceshift48").channels, get_schema("faceshift51").channels
    assert fs48[19:24] == ("JawFwd", "JawLeft", "JawOpen", "JawChew", "JawRight")
    assert fs51[19:24] == ("JawOpen", "LipsTogether", "JawLeft", "JawRight", "JawFwd")
    assert fs51[-3:] == ("Puff", "CheekSquint_L", "CheekSquint_R")
    ark = get_schema("arkit52").channels
    assert list(ark) == sorted(ark) and ark[0] == "browDownLeft" and ark[-1] == "tongueOut"
    mp = get_schema("mediapipe52").channels
    assert mp[0] == "_neutral" and "tongueOut" not in mp and mp[1:] == ark[:-1]
    llf = get_schema("livelinkface61")
    assert llf.channels[0] == "EyeBlinkLeft" and llf.channels[17] == "JawOpen"
    assert llf.channels[52] == "HeadYaw" and llf.weight_channels == 52


def test_faceshift51_to_arkit_is_a_one_to_one_table_with_bases():
    m = conversion_matrix("faceshift51", "arkit52")
    assert m.shape == (51, 52)
    assert (m.sum(axis=1) == 1).all()
    assert m[:, get_schema("arkit52").index["tongueOut"]].sum() == 0
    pairs = conversion_pairs("faceshift51", "arkit52")
    basis = {p.src: p.basis for p in pairs}
    assert basis["EyeBlink_L"] == "documented"
    assert basis["JawOpen"] == "by_name"
    assert basis["LipsTogether"] == "judged" and basis["Puff"] == "judged"
    assert sum(b == "judged" for b in basis.values()) == 8
    back = conversion_matrix("arkit52", "faceshift51")
    np.testing.assert_array_equal(m @ back, np.eye(51))


def test_faceshift48_single_channels_feed_both_sides():
    m = conversion_matrix("faceshift48", "faceshift51")
    s48, s51 = get_schema("faceshift48").index, get_schema("faceshift51").index
    row = m[s48["LipsUpperUp"]]
    assert row[s51["LipsUpperUp_L"]] == 1 and row[s51["LipsUpperUp_R"]] == 1
    assert m[s48["JawChew"]].sum() == 0
    back = conversion_matrix("faceshift51", "faceshift48")
    assert back[s51["Sneer_L"], s48["Sneer"]] == 0.5


def test_chained_conversion_mediapipe_to_faceshift():
    m = conversion_matrix("mediapipe52", "faceshift51")
    mp, fs = get_schema("mediapipe52").index, get_schema("faceshift51").index
    assert m[mp["mouthSmileLeft"], fs["MouthSmile_L"]] == 1
    assert m[mp["_neutral"]].sum() == 0
    llf = conversion_matrix("livelinkface61", "arkit52")
    assert llf[52:].sum() == 0  # angles carry no weight


def test_detect_schema():
    assert detect_schema(get_schema("arkit52").channels).id == "arkit52"
    assert detect_schema(["EyeBlink_L", "JawOpen"]).id == "faceshift51"
    assert detect_schema(["EyeBlink_L", "JawChew"]).id == "faceshift48"
    assert detect_schema(["_neutral", "jawOpen"]).id == "mediapipe52"
    assert detect_schema(["jawOpen"]).id == "arkit52"
    assert detect_schema(["JawOpen", "HeadYaw"]).id == "livelinkface61"
    with pytest.raises(SchemaError, match="'frobnicate'"):
        detect_schema(["jawOpen", "frobnicate"])
    with pytest.raises(SchemaError, match="unknown channel schema"):
        get_schema("nope")
