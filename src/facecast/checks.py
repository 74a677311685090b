"""Checks of numbers a user gives (options, edit values): one-line errors naming the option."""

from __future__ import annotations

import math

from facecast.errors import FacecastError

__all__ = ["MAX_FPS", "finite", "frame_rate", "port", "positive"]

MAX_FPS = 1000.0  # frames per second: above any tracker or scene rate


def finite(value: float, what: str, error: type[FacecastError] = FacecastError) -> float:
    """``value`` when it is a finite number (not NaN or ±inf)."""
    if not math.isfinite(value):
        raise error(f"{what} must be a finite number, not {value}")
    return value


def positive(value: float, what: str, error: type[FacecastError] = FacecastError) -> float:
    """``value`` when it is a finite number above 0."""
    if not (math.isfinite(value) and value > 0):
        raise error(f"{what} must be a positive number, not {value}")
    return value


def frame_rate(value: float, what: str, error: type[FacecastError] = FacecastError) -> float:
    """``value`` when it is a frame rate: above 0 and at most :data:`MAX_FPS`."""
    if not (math.isfinite(value) and 0 < value <= MAX_FPS):
        raise error(f"{what} must be positive and at most {MAX_FPS:g} frames/s, not {value}")
    return value


def port(value: int, what: str = "--port") -> int:
    """A TCP/UDP port number, 0 to 65535."""
    if not 0 <= value <= 65535:
        raise FacecastError(f"{what} {value} is outside 0..65535")
    return value
