import numpy as np
import pytest

from facecast.anim.bake import OneEuro, bake, bake_direct, one_euro, resample
from facecast.anim.simplify import fit_segment, rdp, simplify_samples
from facecast.demo.performance import six_emotions
from facecast.errors import FacecastError, TakeError
from facecast.frames import FrameBatch
from facecast.takes import Take
from tests.anim.bezier_oracle import worst_error


def test_resample_by_source_time_and_hold_across_gaps():
    t = np.array([0.0, 0.1, 0.2, 1.0])
    v = np.array([[0.0], [1.0], [2.0], [3.0]])
    out = resample(t, v, np.array([0.05, 0.15, 0.5, 1.0, 2.0]), max_gap=0.15)
    np.testing.assert_allclose(out[:, 0], [0.5, 1.5, 2.0, 3.0, 3.0])  # 0.2→1.0 is a gap: held


def test_bake_samples_at_the_scene_rate():
    batch, _ = six_emotions()
    baked = bake(Take.from_frames(batch), fps=30)
    assert baked.values.shape == (len(baked.frames), 39) and baked.frames[0] == 0
    assert baked.frames[-1] == int(np.floor(batch.time[-1] * 30 + 1e-9))
    jaw = baked.values[:, baked.rig.index["PJaw.z"]]
    assert jaw.max() > 0.05
    with pytest.raises(TakeError, match="positive"):
        bake(Take.from_frames(batch), fps=0)


def test_bake_direct_is_the_weights_themselves_converted_and_held():
    w = np.zeros((5, 51))
    fs = {"JawOpen": 19}
    w[:, fs["JawOpen"]] = [0.0, 0.4, 0.8, 0.1, 0.2]
    b = FrameBatch(time=np.arange(5) / 60, weights=w, schema="faceshift51", tracked=[1, 1, 1, 0, 0])
    frames, values, names = bake_direct(Take.from_frames(b), fps=120)
    assert names[:3] == ("browDownLeft", "browDownRight", "browInnerUp")  # arkit52 order
    jaw = values[:, names.index("jawOpen")]
    # 120 fps over 60 fps samples: halfway points interpolated; untracked frames hold 0.8
    np.testing.assert_allclose(jaw, [0.0, 0.2, 0.4, 0.6, 0.8, 0.8, 0.8, 0.8, 0.8], atol=1e-6)
    np.testing.assert_array_equal(frames, np.arange(9))
    assert values.max() <= 1.0 and values.min() >= 0.0
    with pytest.raises(TakeError, match="positive"):
        bake_direct(Take.from_frames(b), fps=-1)


def test_bake_holds_untracked_frames():
    w = np.zeros((4, 51))
    w[:, 19] = [0.5, 1.0, 1.0, 0.0]  # JawOpen
    b = FrameBatch(
        time=[0, 1 / 30, 2 / 30, 3 / 30], weights=w, schema="faceshift51", tracked=[1, 1, 0, 0]
    )
    baked = bake(Take.from_frames(b), fps=30)
    jaw = baked.values[:, baked.rig.index["PJaw.z"]]
    assert jaw[2] == jaw[1] == jaw[3] > jaw[0]


def test_one_euro_smooths_noise_and_follows_steps():
    rng = np.random.default_rng(0)
    x = np.r_[np.zeros(60), np.ones(60)][:, None] + rng.normal(0, 0.02, (120, 1))
    y = one_euro(x, 60.0, OneEuro(min_cutoff=1.0, beta=5.0))
    assert np.std(np.diff(y[:50, 0])) < np.std(np.diff(x[:50, 0])) / 2
    assert abs(y[-1, 0] - 1.0) < 0.05


def test_fit_segment_reproduces_a_cubic():
    u = np.linspace(0, 1, 31)
    y = ((1 - u) ** 3 * 0 + 3 * u * (1 - u) ** 2 * 2 + 3 * u**2 * (1 - u) * -1 + u**3 * 0.5)[
        :, None
    ]
    a, b, err = fit_segment(y)
    assert a[0] == pytest.approx(2.0, abs=1e-6) and b[0] == pytest.approx(-1.0, abs=1e-6)
    assert err[0] < 1e-9


@pytest.mark.parametrize("eps", [0.0005, 0.002, 0.01])
def test_simplify_never_exceeds_the_bound_and_beats_rdp(eps):
    batch, _ = six_emotions(noise=0.003, rng=np.random.default_rng(1))
    baked = bake(Take.from_frames(batch), fps=30)
    names = list(baked.channels[:29])
    vals = baked.values[:, :29]
    res = simplify_samples(baked.frames, vals, names, eps)
    measured = worst_error(res.curves, baked.frames, vals, names)  # not the simplifier's own
    assert measured <= eps + 1e-6 and res.worst() == pytest.approx(measured, abs=1e-6)
    assert res.keys_after < res.keys_before / 4
    kept_rdp = sum(
        len(rdp(baked.frames.astype(float), vals[:, c].astype(float), eps)) for c in range(29)
    )
    assert res.keys_after < kept_rdp


def test_aligned_groups_share_keys():
    batch, _ = six_emotions()
    baked = bake(Take.from_frames(batch), fps=30)
    names = ["PMouth_L.x", "PMouth_L.z"]
    vals = baked.values[:, [baked.rig.index[n] for n in names]]
    res = simplify_samples(baked.frames, vals, names, 0.001, groups=[names])
    np.testing.assert_array_equal(res.curves[names[0]].x, res.curves[names[1]].x)
    assert worst_error(res.curves, baked.frames, vals, names) <= 0.001 + 1e-6


def test_simplify_the_real_take_within_the_bound(testdata):
    from facecast.formats import read_frames

    baked = bake(Take.from_frames(read_frames(testdata / "llf_take_alex_rom_3_excerpt60.csv")))
    names = list(baked.channels)
    for eps in (0.0005, 0.002):
        res = simplify_samples(baked.frames, baked.values, names, eps)
        assert worst_error(res.curves, baked.frames, baked.values, names) <= eps + 1e-6
        assert res.keys_after < res.keys_before


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
def test_both_engines_keep_the_bound_on_aligned_and_single_channels(engine):
    batch, _ = six_emotions(noise=0.002, rng=np.random.default_rng(3))
    baked = bake(Take.from_frames(batch), fps=30)
    names = list(baked.channels[:29])
    groups = [names[:3], names[3:5]]
    res = simplify_samples(baked.frames, baked.values[:, :29], names, 0.002, groups, engine=engine)
    assert res.engine == engine
    assert worst_error(res.curves, baked.frames, baked.values[:, :29], names) <= 0.002 + 1e-6
    for g in groups:
        for c in g[1:]:
            np.testing.assert_array_equal(res.curves[c].x, res.curves[g[0]].x)


def test_the_compiled_engine_finds_fewer_keys_with_its_handle_lengths():
    batch, _ = six_emotions(noise=0.002, rng=np.random.default_rng(0))
    baked = bake(Take.from_frames(batch), fps=30)
    names = list(baked.channels[:29])
    fast = simplify_samples(baked.frames, baked.values[:, :29], names, 0.003, engine="compiled")
    plain = simplify_samples(baked.frames, baked.values[:, :29], names, 0.003, engine="numpy")
    for res in (fast, plain):
        assert worst_error(res.curves, baked.frames, baked.values[:, :29], names) <= 0.003 + 1e-6
    assert fast.keys_after < 0.95 * plain.keys_after
    frac = np.concatenate(
        [(c.right[:-1, 0] - c.x[:-1]) / np.diff(c.x) for c in fast.curves.values() if len(c) > 1]
    )
    assert (np.abs(frac - 1 / 3) > 1e-6).any()  # some segments use other handle lengths


def test_unknown_engine_is_refused():
    with pytest.raises(FacecastError, match="unknown engine"):
        simplify_samples(np.arange(3), np.zeros((3, 1)), ["a"], 0.1, engine="gpu")
