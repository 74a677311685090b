"""Shared fixtures: the repository's ``../shared`` folder (skipped cleanly where it is absent)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"


@pytest.fixture
def shared() -> Path:
    """The shared design folder beside the repository; skips the test where it is absent."""
    if not (SHARED / "specs").is_dir():
        pytest.skip("../shared is not present (only CI and developers have it)")
    return SHARED
