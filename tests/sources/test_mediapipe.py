"""MediaPipe source: the model check always runs; a real run needs the model file, which cannot
be downloaded here (set FACECAST_MEDIAPIPE_MODEL to a face_landmarker.task to run it)."""

import importlib.util
import os

import numpy as np
import pytest

from facecast.errors import FacecastError
from facecast.sources.mediapipe import MODEL_URL, check_model, read_video


def test_missing_model_names_where_to_get_it(tmp_path):
    with pytest.raises(FacecastError) as e:
        check_model(tmp_path / "face_landmarker.task")
    assert MODEL_URL in str(e.value) and "does not exist" in str(e.value)
    with pytest.raises(FacecastError, match="pass --model PATH"):
        check_model(None)


MODEL = os.environ.get("FACECAST_MEDIAPIPE_MODEL")


@pytest.mark.skipif(
    not (MODEL and importlib.util.find_spec("mediapipe") and importlib.util.find_spec("cv2")),
    reason="needs facecast[mediapipe] and FACECAST_MEDIAPIPE_MODEL (the model is not on PyPI)",
)
def test_real_video_run(tmp_path):
    import cv2

    path = str(tmp_path / "grey.avi")
    writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 30, (160, 120))
    for i in range(10):
        writer.write(np.full((120, 160, 3), 20 * i, np.uint8))
    writer.release()
    batch = read_video(path, MODEL)
    assert batch.schema.id == "mediapipe52" and len(batch) == 10
    assert not batch.tracked.any()  # no face in a grey picture
    np.testing.assert_allclose(np.diff(batch.time), 1 / 30, atol=2e-3)
