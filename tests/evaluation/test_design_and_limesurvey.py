import csv
import io
import json

import numpy as np
import pytest

from facecast.errors import DataFileError, InputFileError
from facecast.evaluation.design import EKMAN, load_design, paper_design, parse_design
from facecast.evaluation.io import read_responses
from facecast.evaluation.limesurvey import read_limesurvey_csv, survey_tsv, write_limesurvey_export
from facecast.evaluation.responses import MISSING, load_study


def test_paper_design(design):
    assert design.emotion_names == EKMAN
    assert [e.code for e in design.emotions] == ["HAP", "ANG", "DIS", "SUR", "FEA", "SAD"]
    assert design.display_order == ("happiness", "surprise", "fear", "sadness", "anger", "disgust")
    assert len(design.stimuli) == 54 and design.types == ("reference", "live", "rendered")
    assert design.comparisons == (
        ("ideal", "reference"), ("ideal", "live"), ("ideal", "rendered"), ("live", "rendered"),
    )  # fmt: skip
    assert design.stimuli[0].code == "V01" and design.stimuli[53].word_code == "W54"


def test_design_file_round_trip(tmp_path, design):
    path = design.save(tmp_path / "d.json")
    again = load_design(path)
    assert again.to_dict() == design.to_dict()


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        ({"format": "x"}, "format"),
        ({"emotions": ["joy"]}, "emotions"),
        ({"levels": [0, 2, 4]}, "levels"),
        ({"stimuli": [{"id": "a", "type": "live", "emotion": "joy"}]}, "stimuli[0].emotion"),
        ({"stimuli": [{"id": "a", "type": "ideal", "emotion": "anger"}]}, "stimuli[0].type"),
        (
            {"stimuli": [{"id": "a", "type": "live", "emotion": "anger", "code": "1x"}]},
            "stimuli[0].code",
        ),
        ({"normalise_to": "studio"}, "normalise_to"),
        ({"comparisons": [["live", "dream"]]}, "comparisons[0]"),
    ],
)
def test_bad_designs_name_the_field(edit, field):
    base = {
        "format": "facecast.study-design",
        "version": 1,
        "id": "t",
        "stimuli": [{"id": "a", "type": "live", "emotion": "anger"}],
    }
    with pytest.raises(DataFileError) as e:
        parse_design(base | edit, "t.json")
    assert "t.json" in str(e.value) and repr(field) in str(e.value)


def test_survey_structure(design):
    rows = list(csv.reader(io.StringIO(survey_tsv(design)), delimiter="\t"))
    header = rows[0]
    assert header[:3] == ["class", "type/scale", "name"]
    col = {h: i for i, h in enumerate(header)}
    groups = [r for r in rows[1:] if r[col["class"]] == "G"]
    video_groups = [g for g in groups if g[col["random_group"]] == "VIDEOS"]
    assert len(groups) == 57 and len(video_groups) == 54  # the paper's 57 pages
    assert ["S", "", "format", "", "G"] == rows[1][:5]
    questions = [r for r in rows[1:] if r[col["class"]] == "Q"]
    arrays = [q for q in questions if q[col["type/scale"]] == "F"]
    lists = [q for q in questions if q[col["type/scale"]] == "L" and q[col["name"]].startswith("W")]
    assert len(arrays) == 54 and len(lists) == 54
    i = rows.index(arrays[0])
    assert [r[col["name"]] for r in rows[i + 1 : i + 7]] == [
        "HAP",
        "SUR",
        "FEA",
        "SAD",
        "ANG",
        "DIS",
    ]
    assert [r[col["name"]] for r in rows[i + 7 : i + 13]] == ["0", "1", "2", "3", "4", "5"]
    assert "videos/ref-hap.mp4" in arrays[0][col["text"]]
    assert all(len(r) == len(header) for r in rows)


def test_round_trip_through_an_export(tmp_path, study):
    path = write_limesurvey_export(study, tmp_path / "export.csv")
    raw = path.read_bytes()
    assert raw.startswith(b'\xef\xbb\xbf"id";"submitdate"') and raw.endswith(b"\r\n\r\n")
    again = read_limesurvey_csv(path, study.design)
    assert again.respondents == study.respondents
    np.testing.assert_array_equal(again.ratings, study.ratings)
    np.testing.assert_array_equal(again.words, study.words)
    np.testing.assert_array_equal(again.complete, study.complete)
    saved = again.save(tmp_path / "study.json")
    loaded = load_study(saved)
    np.testing.assert_array_equal(loaded.ratings, study.ratings)
    assert loaded.design.to_dict() == study.design.to_dict()


def _export(small, rows, header=None, sep=";", quote=True):
    """A LimeSurvey-style export written by hand (the test's own writer)."""
    if header is None:
        header = ["id", "submitdate", "lastpage", "startlanguage", "seed"]
        for s in small.stimuli:
            header += [f"{s.code}[{c}]" for c in ("HAP", "ANG")] + [s.word_code]
    q = (lambda c: f'"{c}"') if quote else (lambda c: c)
    lines = [sep.join(q(h) for h in header)] + [sep.join(q(c) for c in r) for r in rows]
    return "\ufeff" + "\r\n".join(lines) + "\r\n\r\n"


ROW1 = [
    "7",
    "2015-03-01 10:00",
    "7",
    "en",
    "123",
    "5",
    "0",
    "HAP",
    "0",
    "4",
    "ANG",
    "4",
    "1",
    "HAP",
    "1",
    "3",
    "ANG",
]
ROW2 = ["9", "", "4", "en", "77", "3", "", "HAP", "", "", "", "", "", "", "0", "5", "ANG"]


def test_hand_written_export_imports_by_code(tmp_path, small_design):
    p = tmp_path / "e.csv"
    p.write_text(_export(small_design, [ROW1, ROW2]), encoding="utf-8")
    r = read_limesurvey_csv(p, small_design)
    assert r.respondents == ("7", "9")
    assert r.complete.tolist() == [True, False]
    assert r.ratings[0].tolist() == [[5, 0], [0, 4], [4, 1], [1, 3]]
    assert r.ratings[1, 0].tolist() == [3, MISSING] and (r.ratings[1, 1:3] == MISSING).all()
    assert r.words.tolist() == [[0, 1, 0, 1], [0, MISSING, MISSING, 1]]
    # unquoted cells and ExpressionScript headings (V01_HAP) read the same
    header = ["id", "submitdate", "lastpage", "startlanguage", "seed"]
    for s in small_design.stimuli:
        header += [f"{s.code}_HAP", f"{s.code}_ANG", s.word_code]
    p.write_text(_export(small_design, [ROW1, ROW2], header=header, quote=False), encoding="utf-8")
    again = read_limesurvey_csv(p, small_design)
    np.testing.assert_array_equal(again.ratings, r.ratings)


@pytest.mark.parametrize(
    ("mutate", "expect"),
    [
        (lambda h, rows: (h[:-1], [r[:-1] for r in rows]), "missing column 'W04'"),
        (
            lambda h, rows: ([*h, "V99[HAP]"], [[*r, "1"] for r in rows]),
            "column 'V99[HAP]': unknown column",
        ),
        (lambda h, rows: (h, [ROW1, ROW1]), "row 3, column 'id': response id '7' appears twice"),
        (
            lambda h, rows: (h, [[*ROW1[:5], "6", *ROW1[6:]]]),
            "row 2, column 'V01[HAP]': rating '6' is not one of 0..5",
        ),
        (
            lambda h, rows: (h, [[*ROW1[:7], "JOY", *ROW1[8:]]]),
            "row 2, column 'W01': unknown answer code 'JOY'",
        ),
        (lambda h, rows: (h[1:], [r[1:] for r in rows]), "missing column 'id'"),
        (lambda h, rows: (h, [ROW1[:-2]]), "row 2: has 15 cells, the header has 17"),
    ],
)
def test_malformed_exports(tmp_path, small_design, mutate, expect):
    header = ["id", "submitdate", "lastpage", "startlanguage", "seed"]
    for s in small_design.stimuli:
        header += [f"{s.code}[HAP]", f"{s.code}[ANG]", s.word_code]
    h, rows = mutate(header, [ROW1])
    p = tmp_path / "bad.csv"
    p.write_text(_export(small_design, rows, header=h), encoding="utf-8")
    with pytest.raises(InputFileError) as e:
        read_limesurvey_csv(p, small_design)
    assert str(e.value).startswith(str(p)) and expect in str(e.value)


def test_wrong_separator(tmp_path, small_design):
    p = tmp_path / "comma.csv"
    p.write_text(_export(small_design, [ROW1], sep=","), encoding="utf-8")
    with pytest.raises(InputFileError) as e:
        read_limesurvey_csv(p, small_design)
    expect = "row 1: not a ';'-separated LimeSurvey response export (the header is ','-separated)"
    assert expect in str(e.value)


def test_extra_columns_can_be_allowed(tmp_path, small_design):
    header = ["id", "submitdate", "lastpage", "startlanguage", "seed", "interviewtime"]
    for s in small_design.stimuli:
        header += [f"{s.code}[HAP]", f"{s.code}[ANG]", s.word_code]
    p = tmp_path / "x.csv"
    p.write_text(
        _export(small_design, [[*ROW1[:5], "812", *ROW1[5:]]], header=header), encoding="utf-8"
    )
    with pytest.raises(InputFileError, match="'interviewtime': unknown column"):
        read_limesurvey_csv(p, small_design)
    assert read_limesurvey_csv(p, small_design, allow_extra=True).ratings[0, 0].tolist() == [5, 0]


LONG = """respondent,stimulus,scale,rating
a,r-hap,happiness,5
a,r-hap,anger,0
a,r-hap,word,happiness
a,l-ang,ANG,4
b,r-hap,HAP,2
"""


def test_long_csv(tmp_path, small_design):
    p = tmp_path / "long.csv"
    p.write_text(LONG)
    r = read_responses(p, small_design)
    assert r.respondents == ("a", "b")
    assert r.ratings[0, 0].tolist() == [5, 0] and r.ratings[0, 3, 1] == 4
    assert r.words[0, 0] == 0 and r.words[1, 0] == MISSING
    assert not r.complete.any()  # nobody rated every stimulus


@pytest.mark.parametrize(
    ("extra", "expect"),
    [
        ("a,r-zzz,happiness,1\n", "row 7, column 'stimulus': unknown stimulus 'r-zzz'"),
        ("a,r-hap,joy,1\n", "row 7, column 'scale': unknown scale 'joy'"),
        ("a,l-hap,happiness,9\n", "row 7, column 'rating': rating '9' is not one of 0..5"),
        ("a,r-hap,happiness,1\n", "row 7, column 'rating': given twice (first on row 2)"),
    ],
)
def test_bad_long_csv(tmp_path, small_design, extra, expect):
    p = tmp_path / "long.csv"
    p.write_text(LONG + extra)
    with pytest.raises(InputFileError, match=expect.replace("(", r"\(").replace(")", r"\)")):
        read_responses(p, small_design)


def test_study_file_checks_its_design(tmp_path, study, small_design):
    path = study.save(tmp_path / "s.json")
    assert read_responses(path).design.id == study.design.id
    with pytest.raises(DataFileError, match="imported with design"):
        read_responses(path, small_design)
    json.loads(path.read_text())  # valid JSON
    assert paper_design().id == study.design.id
