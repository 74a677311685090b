"""Shared fixtures: the test data kept in the repository (``tests/data``, provenance and licences
in its ``PROVENANCE.md``), so a user's clone runs every test."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


@pytest.fixture
def testdata() -> Path:
    """The folder of real recordings and the paper's calibration figures."""
    return DATA
