"""The stream clock's rules on hand-made sequences, checked against the times they must give."""

import numpy as np
import pytest

from facecast.sources.transport.clock import MAX_STEP, StreamClock


def run(pairs):
    c = StreamClock()
    return np.array([c.assign(s, r) for s, r in pairs]), c


def test_a_good_clock_is_kept_even_when_sent_faster_than_real_time():
    # 600 frames at 60 fps sent in 0.06 s (facecast send --rate max)
    t, c = run([(100 + i / 60, 5000 + i * 1e-4) for i in range(600)])
    np.testing.assert_allclose(t, 100 + np.arange(600) / 60)
    assert c.fallbacks == 0


@pytest.mark.parametrize("claim", [1e305, float("nan"), float("inf"), None, 99.0, 2**31 / 60])
def test_one_bad_claim_falls_back_to_arrival_and_the_clock_goes_on(claim):
    pairs = [(i / 60, 10 + i / 60) for i in range(10)]
    pairs.insert(5, (claim, 10 + 4.5 / 60))
    t, c = run(pairs)
    assert c.fallbacks == 1 and (np.diff(t) > 0).all()
    assert t[5] == pytest.approx(4 / 60 + 0.5 / 60)  # the previous time plus the arrival gap
    np.testing.assert_allclose(np.delete(t, 5), np.arange(10) / 60)  # the others keep theirs


def test_repeated_timecodes_take_their_arrival_spacing():
    # pylivelinkface: 8 frames 2 ms apart share each timecode
    pairs = [((i // 8) / 60, 50 + i * 0.002) for i in range(32)]
    t, c = run(pairs)
    assert (np.diff(t) > 0).all() and c.fallbacks == 28
    assert t[1] - t[0] == pytest.approx(0.002)


def test_a_restarted_sender_clock_is_followed_again_after_a_few_frames():
    before = [(1000 + i / 30, i / 30) for i in range(30)]
    after = [(i / 30, 1 + i / 30) for i in range(30)]  # the tracker restarted at 0
    t, c = run(before + after)
    assert c.reanchors == 1 and c.fallbacks == 3 and (np.diff(t) > 0).all()
    np.testing.assert_allclose(np.diff(t[34:]), 1 / 30)  # its own clock once more
    assert t[-1] - t[0] < 2 + MAX_STEP


def test_no_claims_at_all_is_arrival_time_and_a_late_first_claim_continues_from_it():
    t, c = run([(None, 7 + i / 10) for i in range(5)] + [(36000 + i / 10, 7.5 + i / 10)
                                                          for i in range(5)])  # fmt: skip
    np.testing.assert_allclose(t, 7 + np.arange(10) / 10)
    assert c.fallbacks == 5


def test_a_huge_forward_claim_cannot_stretch_the_take():
    # every frame claims one hour more: the length stays bounded by arrival plus MAX_STEP a frame
    t, c = run([(i * 3600.0, i / 60) for i in range(100)])
    assert t[-1] - t[0] <= 100 / 60 + 100 * MAX_STEP and c.fallbacks == 99


def test_a_fallback_after_a_stall_does_not_make_the_good_frames_after_it_fall_back():
    # frame 10 arrives 50 ms late with a bad claim; frames 11.. keep their own clock
    pairs = [(i / 1000, i / 1000) for i in range(10)]
    pairs.append((float("nan"), 0.059))
    pairs += [(i / 1000, 0.059 + (i - 10) * 1e-5) for i in range(11, 100)]
    t, c = run(pairs)
    assert c.fallbacks == 1 and (np.diff(t) > 0).all()
    np.testing.assert_allclose(t[-30:], np.arange(70, 100) / 1000)  # back on the source clock
