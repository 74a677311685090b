"""MediaPipe Face Landmarker from a video file or a webcam (optional: ``facecast[mediapipe]``).

MediaPipe's ``face_blendshapes`` output (capture-protocols §8) is looked up by category name
into the ``mediapipe52`` schema (``_neutral`` kept as sent, ``tongueOut`` absent). The model
bundle is not in the wheel: the user downloads ``face_landmarker.task`` and passes
``--model PATH``; facecast never downloads it. Frames are read with OpenCV, timestamps are the
video's (monotonic, as the video mode requires); the image is not mirrored, so Left/Right are
the subject's.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from facecast.channels import get_schema
from facecast.errors import FacecastError
from facecast.frames import FrameBatch
from facecast.sources.frame import Frame, frames_to_batch

__all__ = ["MODEL_URL", "check_model", "read_video", "video_frames"]

MODEL_URL = (
    "https://storage.googleapis.com/mediapipe-models/face_landmarker/face_landmarker/"
    "float16/1/face_landmarker.task"
)


def check_model(model: str | os.PathLike | None) -> Path:
    """The model path, or a clear error saying where to get the model."""
    if model is None or not Path(model).is_file():
        where = f" ({model} does not exist)" if model is not None else ""
        raise FacecastError(
            f"the MediaPipe source needs the Face Landmarker model{where}: download "
            f"face_landmarker.task from {MODEL_URL} and pass --model PATH"
        )
    return Path(model)


def _import():
    try:
        import cv2
        import mediapipe as mp
        from mediapipe.tasks.python import vision
        from mediapipe.tasks.python.core.base_options import BaseOptions
    except ImportError as e:
        raise FacecastError(
            "the MediaPipe source needs its extra: pip install 'facecast[mediapipe]' "
            f"(missing: {e.name})"
        ) from e
    return cv2, mp, vision, BaseOptions


def video_frames(
    video: str | int, model: str | os.PathLike, max_frames: int | None = None
) -> Iterator[Frame]:
    """Frames from a video file (path) or a camera (index), one per video frame with a face;
    frames without a face come out untracked with zero weights."""
    model = check_model(model)
    cv2, mp, vision, base_options = _import()
    schema = get_schema("mediapipe52")
    options = vision.FaceLandmarkerOptions(
        base_options=base_options(model_asset_path=str(model)),
        running_mode=vision.RunningMode.VIDEO,
        output_face_blendshapes=True,
        num_faces=1,
    )
    cap = cv2.VideoCapture(video)
    if not cap.isOpened():
        raise FacecastError(f"cannot open video {video!r}")
    fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
    n = 0
    try:
        with vision.FaceLandmarker.create_from_options(options) as landmarker:
            while max_frames is None or n < max_frames:
                ok, bgr = cap.read()
                if not ok:
                    break
                t_ms = round(n * 1000.0 / fps)
                image = mp.Image(
                    image_format=mp.ImageFormat.SRGB, data=cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
                )
                result = landmarker.detect_for_video(image, t_ms)
                weights = np.zeros(len(schema), dtype=np.float32)
                tracked = bool(result.face_blendshapes)
                if tracked:
                    for c in result.face_blendshapes[0]:
                        if c.category_name in schema.index:
                            weights[schema.index[c.category_name]] = c.score
                yield Frame(
                    schema=schema.id, weights=weights, source_time=t_ms / 1000.0, tracked=tracked
                )
                n += 1
    finally:
        cap.release()


def read_video(
    video: str | int, model: str | os.PathLike, max_frames: int | None = None
) -> FrameBatch:
    """All frames of a video as a ``mediapipe52`` FrameBatch."""
    frames = list(video_frames(video, model, max_frames))
    if not frames:
        raise FacecastError(f"no frames in video {video!r}")
    return frames_to_batch(frames)
