import numpy as np
import pytest

from facecast.evaluation.design import paper_design, parse_design
from facecast.evaluation.simulate import simulate_study


@pytest.fixture(scope="session")
def design():
    return paper_design()


@pytest.fixture(scope="session")
def study(design):
    return simulate_study(design, np.random.default_rng(11), respondents=40, complete=12)


@pytest.fixture
def small_design():
    """Two emotions, two types, four videos: small enough to write exports by hand."""
    return parse_design(
        {
            "format": "facecast.study-design",
            "version": 1,
            "id": "small",
            "emotions": ["happiness", "anger"],
            "levels": [0, 1, 2, 3, 4, 5],
            "stimuli": [
                {"id": "r-hap", "type": "reference", "emotion": "happiness"},
                {"id": "r-ang", "type": "reference", "emotion": "anger"},
                {"id": "l-hap", "type": "live", "emotion": "happiness"},
                {"id": "l-ang", "type": "live", "emotion": "anger"},
            ],
        },
        "small.json",
    )
