"""tools/rate_expressions.py, the second judge (face-api.js's expression classifier in Chromium):
read against a photograph whose expression is known (scikit-image's astronaut, Eileen Collins,
smiling; public domain, NASA), a frame with no face, and hostile page requests."""

from __future__ import annotations

import sys
from types import SimpleNamespace

import numpy as np
import pytest

from facecast.channels import get_schema
from facecast.frames import FrameBatch
from facecast.takes import Take
from tests.conftest import ROOT

TOOLS = ROOT / "tools"


def _tool():
    sys.path.insert(0, str(TOOLS))
    try:
        import rate_expressions
    finally:
        sys.path.remove(str(TOOLS))
    return rate_expressions


def _needs_browser(tool) -> None:
    pytest.importorskip("playwright", reason="needs Playwright (make installs it)")
    if tool.missing():
        pytest.skip(tool.missing())


def _take(path, labels, seconds=2.0, fps=30.0):
    t = np.arange(int(seconds * fps)) / fps
    schema = get_schema("arkit52")
    batch = FrameBatch(time=t, weights=np.zeros((len(t), len(schema))), schema=schema)
    Take.from_frames(batch, meta={"labels": labels}).save(path)
    return path


def test_a_smiling_photograph_reads_as_happiness_and_a_blank_frame_as_no_face(tmp_path):
    """The photograph's first second is labelled happiness, its second anger: the classifier
    reads happy in both (so the first is recognised and the second not); a grey second
    labelled surprise has no face to read."""
    skimage_data = pytest.importorskip("skimage.data", reason="needs scikit-image")
    tool = _tool()
    _needs_browser(tool)
    from PIL import Image

    from facecast.video import encode_frames

    face = skimage_data.astronaut()[:, 64:448]  # 512×384: the face, centred
    frames = tmp_path / "frames"
    frames.mkdir()
    grey = np.full_like(face, 128)
    for i in range(90):
        Image.fromarray(face if i < 60 else grey).save(frames / f"frame_{i:06d}.png")
    video = encode_frames(frames, 30.0, tmp_path / "photo.mp4")
    labels = [[0.0, 1.0, "happiness"], [1.0, 2.0, "anger"], [2.0, 3.0, "surprise"]]
    take = _take(tmp_path / "photo.fctake", labels)
    segments = tool.rate(video, take, every=5)
    happy, anger, blank = segments
    assert happy["emotion"] == "happiness" and happy["detected"] == happy["frames"] > 0
    assert happy["top"] == "happy" and happy["recognised"] is True
    assert happy["reading"]["happy"] > 0.5
    assert anger["top"] == "happy" and anger["recognised"] is False
    assert blank["frames"] > 0 and blank["detected"] == 0 and "top" not in blank
    # a folder of frames reads the same (its rate from the take)
    again = tool.rate(frames, take, every=5)
    assert [s.get("top") for s in again] == ["happy", "happy", None]


class _Route:
    def __init__(self, url):
        self.request = SimpleNamespace(url=url)
        self.answer = None

    def fulfill(self, status, body, headers=None, **_):
        self.answer = (status, body)


HOSTILE = ["../" * 12 + "etc/passwd", "dist/" + "../" * 12 + "etc/hostname",
           "../face-api/package.json/../../../../package.json",
           "wasm/../../tfjs-core/package.json", "model/nothing.bin"]  # fmt: skip


@pytest.mark.parametrize("path", HOSTILE)
def test_the_page_is_served_nothing_outside_the_two_packages(path):
    """The page fetches the classifier's files through a route: a request outside the npm
    package's folder (or for a file that is not there) gets a 404, not the file."""
    tool = _tool()
    r = _Route(tool.HOST + path)
    tool.serve(r)
    assert r.answer == (404, "")


def test_the_page_is_served_the_classifiers_own_files():
    tool = _tool()
    if not (tool.FACE_API / "model").is_dir():
        pytest.skip("face-api is not installed (make node-tools)")
    r = _Route(tool.HOST + "model/face_expression_model-weights_manifest.json")
    tool.serve(r)
    status, body = r.answer
    manifest = tool.FACE_API / "model" / "face_expression_model-weights_manifest.json"
    assert status == 200 and body == manifest.read_bytes()


@pytest.mark.parametrize("bad", ["take", "every"])
def test_a_bad_take_or_option_is_one_line_and_exit_1(tmp_path, bad):
    """An unreadable take or ``--every 0``: one line naming it, exit code 1, no traceback."""
    import subprocess

    video = tmp_path / "v.mp4"
    video.write_bytes(b"not read before the take and options are checked")
    take = tmp_path / "t.fctake"
    if bad == "take":
        take.write_text("garbage")
        extra = []
    else:
        _take(take, [[0.0, 1.0, "happiness"]])
        extra = ["--every", "0"]
    tool = _tool()
    if tool.missing():  # checked before the take and the options
        pytest.skip(tool.missing())
    r = subprocess.run([sys.executable, str(TOOLS / "rate_expressions.py"), str(video), str(take),
                        *extra], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 1 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and (str(take) in lines[0] if bad == "take" else "--every" in lines[0])
