"""PNG frames into an H.264 MP4 with imageio-ffmpeg's binary: what the Blender job's ``render``
does after drawing the frames, and what a batch does to join a take's frame ranges rendered on
several machines (:mod:`facecast.batch`)."""

from __future__ import annotations

import os
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

from facecast.errors import FacecastError

__all__ = ["encode_frames", "ffmpeg_exe"]


def ffmpeg_exe() -> str:
    """imageio-ffmpeg's ffmpeg binary (one line naming the missing package otherwise)."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise FacecastError(
            "encoding a video needs imageio-ffmpeg (pip install imageio-ffmpeg)"
        ) from None
    return imageio_ffmpeg.get_ffmpeg_exe()


def encode_frames(
    frames: str | os.PathLike | Sequence[str | os.PathLike],
    fps: float,
    output: str | os.PathLike,
    side_video: str | None = None,
) -> Path:
    """Encode PNG frames as H.264 (yuv420p, padded to even sizes) into ``output``, beside
    ``side_video`` (scaled to the same height) when given.

    ``frames`` is a folder of ``frame_000000.png``, ``frame_000001.png``, … or a list of PNG
    files in order (the frame ranges of one take, joined)."""
    exe = ffmpeg_exe()
    output = Path(output)
    if isinstance(frames, str | os.PathLike):
        return _encode(exe, Path(frames), fps, output, side_video)
    if not frames:
        raise FacecastError("no frames to encode", file=str(output))
    with tempfile.TemporaryDirectory(prefix="facecast-frames-") as tmp:
        for i, png in enumerate(frames):  # the files in order, as one numbered sequence
            os.symlink(Path(png).resolve(), Path(tmp) / f"frame_{i:06d}.png")
        return _encode(exe, Path(tmp), fps, output, side_video)


def _encode(exe: str, folder: Path, fps: float, output: Path, side_video: str | None) -> Path:
    cmd = [exe, "-y", "-loglevel", "error", "-framerate", f"{fps:g}"]
    cmd += ["-i", str(folder / "frame_%06d.png")]
    if side_video:
        cmd += ["-i", side_video, "-filter_complex",
                "[1:v][0:v]scale2ref=oh*mdar:ih[perf][face];[perf][face]hstack=inputs=2,"
                "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-shortest"]  # fmt: skip
    else:
        cmd += ["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]
    cmd += ["-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4", str(output)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FacecastError(f"ffmpeg failed: {proc.stderr.strip()[-500:]}", file=str(output))
    return output
