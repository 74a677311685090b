"""The built-in six-emotion performance: prototypes as data, and the paper mapping on them."""

import numpy as np
import pytest

from facecast.demo.performance import EMOTIONS, prototypes, six_emotions
from facecast.errors import FacecastError
from facecast.retarget import retarget as _retarget


def retarget(batch):
    return _retarget(batch, "paper")  # the paper's mapping on the demo


def test_prototypes_use_arkit_names_and_the_paper_order():
    protos = prototypes()
    assert tuple(protos) == EMOTIONS == (
        "happiness", "anger", "disgust", "surprise", "fear", "sadness",
    )  # fmt: skip
    assert protos["happiness"]["mouthSmileLeft"] > 0 and protos["happiness"]["cheekSquintLeft"] > 0


def test_performance_is_deterministic_and_noise_needs_an_rng():
    a, segs = six_emotions()
    b, _ = six_emotions()
    np.testing.assert_array_equal(a.weights, b.weights)
    assert [s.emotion for s in segs] == list(EMOTIONS)
    assert a.schema.id == "arkit52" and (a.weights >= 0).all() and (a.weights <= 1).all()
    with pytest.raises(FacecastError, match="rng"):
        six_emotions(noise=0.01)
    n1, _ = six_emotions(noise=0.02, rng=np.random.default_rng(1))
    n2, _ = six_emotions(noise=0.02, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(n1.weights, n2.weights)
    assert not np.array_equal(n1.weights, a.weights)


def test_emotions_move_the_face_board_as_expected():
    batch, segs = six_emotions()
    out = retarget(batch)
    apex = {
        s.emotion: int(np.searchsorted(out.time, (s.apex_start + s.apex_end) / 2)) for s in segs
    }

    def at(emotion, channel):
        return float(out.column(channel)[apex[emotion]])

    # smile: both corners up (negative z) and the mouth retracts
    assert at("happiness", "PMouth_L.z") < -0.1 and at("happiness", "PMouth_R.z") < -0.1
    assert at("happiness", "mouth_retraction") > 0.2
    # surprise: brows up (negative z), mouth open (positive z), lids open
    assert at("surprise", "PBrows.z") < -0.05 and at("surprise", "PJaw.z") > 0.05
    assert at("surprise", "PUpLid_L.z") < 0
    # anger: brows down; disgust: nose wrinkles up; sadness: corners down
    assert at("anger", "PBrows.z") > 0.1
    assert at("disgust", "PNose.z") < -0.1
    assert at("sadness", "PMouth_L.z") > 0.05 and at("sadness", "mouth_retraction") == 0.0
    # neutral between emotions (outside blinks): controls at rest, except the lids, which the
    # paper's EyeDown/EyeUp rows move with the gaze (the take's eyeLook weights)
    first = segs[0]
    rest = out.values[: int(first.start * 60) - 1]
    lids = [i for i, c in enumerate(out.channels[:29]) if "Lid" in c]
    others = [i for i in range(29) if i not in lids]
    assert not rest[:, others].any() and rest[:, lids].any()
