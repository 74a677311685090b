"""The mapping error metric and the automatic solve, on the real assets."""

import json
import subprocess
import sys

import numpy as np
import pytest

from facecast.demo.performance import EMOTIONS
from facecast.errors import MappingError
from facecast.frames import FrameBatch
from facecast.retarget import Retargeter, load_mapping, parse_mapping
from facecast.retarget.error import mapping_error, standard_poses
from facecast.retarget.solve import compress_inverse, set_row, solve_from_examples, solve_geometric
from facecast.rig import load_rig
from tests.conftest import ROOT


def test_standard_pose_set():
    p = standard_poses()
    assert len(p.names) == 52 + 6 + 15 and p.weights.shape == (73, 52)
    assert p.kinds.count("emotion") == 6 and "happiness+anger" in p.names
    assert p.weights[:52].sum() == 52


def test_an_exact_mapping_has_zero_error(model):
    names = load_rig("arkit-board").controls
    identity = parse_mapping(
        {
            "format": "facecast.mapping", "version": 1, "id": "identity",
            "source_schema": "arkit52", "rig": "arkit-board",
            "entries": [{"source": c.name, "control": c.name, "offset": [1, 0, 0]} for c in names],
            "steps": {"log_compression": {"enabled": False}},
        },
        "identity",
    )  # fmt: skip
    report = mapping_error(identity, model=model)
    assert report.overall["max_mm"] < 1e-3


def test_solved_mapping_halves_the_paper_error(model):
    poses = standard_poses()
    paper = mapping_error("paper", poses=poses, model=model)
    auto = mapping_error("auto", poses=poses, model=model)
    assert auto.overall["mean_mm"] <= paper.overall["mean_mm"] / 2
    pp = {r["pose"]: r["mean_mm"] for r in paper.per_pose()}
    pa = {r["pose"]: r["mean_mm"] for r in auto.per_pose()}
    for e in EMOTIONS:
        assert pa[e] <= pp[e], e
    assert set(auto.per_region()) == {"brows", "eyes", "mouth", "jaw"}
    assert paper.distances.shape == (73, len(model.region))


def test_solve_single_shapes_and_presets(model):
    auto = solve_geometric(model)
    rows = {}
    for e in auto.entries:
        rows.setdefault(e.source, {})[e.control] = e.offset
    assert rows["jawOpen"]["PJaw"][2] == pytest.approx(0.25, abs=1e-3)
    assert rows["eyeBlinkLeft"]["PUpLid_L"][2] == pytest.approx(0.25, abs=1e-3)  # same side
    assert "jawLeft" not in rows and auto.steps.bone_linear[0].terms == {
        "jawLeft": 5.0,
        "jawRight": -5.0,
    }
    shipped = json.loads((ROOT / "src/facecast/retarget/presets/auto.json").read_text())
    fresh = auto.to_dict()
    assert shipped["steps"] == fresh["steps"] and shipped["source_schema"] == "arkit52"
    # the shipped preset is what the solver gives (up to last-digit differences of the BLAS)
    key = {(e["source"], e["control"]): e["offset"] for e in shipped["entries"]}
    again = {(e["source"], e["control"]): e["offset"] for e in fresh["entries"]}
    common = key.keys() & again.keys()
    assert len(common) >= 0.95 * max(len(key), len(again))
    assert max(abs(a - b) for k in common for a, b in zip(key[k], again[k], strict=True)) < 1e-3
    # the variants on two shapes only (the full solves take most of a minute under load)
    two = ["jawOpen", "eyeBlinkLeft"]
    fs = solve_geometric(model, source_schema="faceshift51", only=two)
    assert fs.source_schema == "faceshift51" and {e.source for e in fs.entries} == {
        "JawOpen",
        "EyeBlink_L",
    }
    with pytest.raises(MappingError, match="not ARKit shapes: nope"):
        solve_geometric(model, only=["jawOpen", "nope"])
    logged = solve_geometric(model, log_compression=True, only=two)
    assert logged.steps.log_compression.enabled
    r = Retargeter(logged)
    one = FrameBatch(time=[0.0], weights=np.eye(52)[[24]], schema="arkit52")  # jawOpen
    assert r.process(one).column("PJaw.z")[0] == pytest.approx(0.25, abs=1e-3)


def test_example_based_solve_recovers_a_linear_mapping():
    rig = load_rig("mhx-panel")
    rng = np.random.default_rng(0)
    truth = rng.normal(0, 0.05, (52, rig.n_control_channels))
    x = rng.random((200, 52))
    u = np.zeros((200, len(rig.channels)))
    u[:, : rig.n_control_channels] = x @ truth
    frames = FrameBatch(time=np.arange(200.0), weights=x, schema="arkit52")
    m = solve_from_examples(frames, u, rig)
    got = Retargeter(m).process(frames).values[:, : rig.n_control_channels]
    np.testing.assert_allclose(got, np.clip(x @ truth, -0.25, 0.25), atol=1e-4)
    logged = solve_from_examples(frames, u, rig, log_compression=True)
    got = Retargeter(logged).process(frames).values[:, : rig.n_control_channels]
    assert np.abs(got - np.clip(x @ truth, -0.25, 0.25)).mean() < 0.05  # compression is nonlinear


def test_set_row_is_art_directed_editing():
    paper = load_mapping("paper")
    edited = set_row(paper, "JawOpen", {"PJaw.z": 0.2, "PMouthMid.z": -0.1})
    rows = {(e.source, e.control): e.offset for e in edited.entries}
    assert rows[("JawOpen", "PJaw")][2] == pytest.approx(float(compress_inverse(0.2)), abs=1e-6)
    assert ("JawOpen", "PUpLip_R") not in rows
    assert rows[("EyeBlink_L", "PUpLid_R")] == (0.0, 0.0, 0.25)  # other rows kept
    r = Retargeter(edited)
    s = np.zeros((1, 51))
    s[0, 19] = 1.0  # JawOpen
    out = r.process(FrameBatch(time=[0.0], weights=s, schema="faceshift51"))
    assert out.column("PJaw.z")[0] == pytest.approx(0.2, abs=1e-6)


def test_cli_evaluate_solve_heatmap_info(tmp_path, model):
    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "facecast", *map(str, args)], capture_output=True, text=True
        )

    r = run("mapping", "evaluate", "--mapping", "paper", "--json")
    data = json.loads(r.stdout)
    assert set(data["overall"]) == {"mean_mm", "p95_mm", "max_mm"} and len(data["poses"]) == 73
    r = run("mapping", "solve", "--source-schema", "faceshift51", "-o", tmp_path / "fs.json")
    assert r.returncode == 0 and "standard poses: mean" in r.stderr
    assert load_mapping(tmp_path / "fs.json").source_schema == "faceshift51"
    # refit reports the paper's own error first: the same figure as `mapping evaluate` gave
    before = f"standard poses: mean {data['overall']['mean_mm']:.3f} -> "
    for sides, lid in (("performer", "PUpLid_L"), ("base", "PUpLid_R")):
        r = run("mapping", "refit", "--sides", sides, "-o", tmp_path / f"{sides}.json")
        assert r.returncode == 0 and before in r.stderr, r.stderr
        fit = load_mapping(tmp_path / f"{sides}.json")
        assert {e.control for e in fit.entries if e.source == "EyeBlink_L"} == {lid}
    r = run("mapping", "refit", "--sides", "mirror", "-o", tmp_path / "bad.json")
    assert r.returncode == 1 and "sides must be" in r.stderr
    assert not (tmp_path / "bad.json").exists()
    r = run("mapping", "heatmap", "--mapping", "auto", "--pose", "fear", "-o", tmp_path / "e.png")
    assert r.returncode == 0 and (tmp_path / "e.png").read_bytes()[:4] == b"\x89PNG"
    r = run("mapping", "heatmap", "--pose", "grin", "-o", tmp_path / "x.png")
    assert r.returncode == 1 and "unknown pose 'grin'" in r.stderr
    r = run("assets", "info", "--json")
    info = json.loads(r.stdout)
    assert info["face_units"] == 52 and info["expression_units"] == 34 and "CC0" in json.dumps(info)
    csv = tmp_path / "poses.csv"
    csv.write_text("time,jawOpen,mouthSmileLeft\n0,1,0\n1,0,1\n")
    r = run("mapping", "evaluate", "--mapping", "auto", "--poses", csv, "--json")
    assert [p["pose"] for p in json.loads(r.stdout)["poses"]] == ["row 1", "row 2"]


def _other_side(name):
    for a, b in (("_L", "_R"), ("_R", "_L")):
        if name.endswith(a):
            return name[: -len(a)] + b
    return name


def test_refit_keeps_the_authors_entries_and_lowers_the_error(model):
    """``paper-fit``: only entries of the paper's matrix (same source and axes; each control on
    the performer's side, the paper's left/right swap undone), the paper's steps; measured
    closer to the directly driven face."""
    from facecast.retarget.solve import refit

    paper = load_mapping("paper")
    fit = refit(paper, model)
    allowed = {(e.source, _other_side(e.control)): e.offset for e in paper.entries}
    for e in fit.entries:
        assert (e.source, e.control) in allowed, (e.source, e.control)
        base = allowed[(e.source, e.control)]
        assert all(b != 0 for a, b in zip(e.offset, base, strict=True) if a != 0), e
    assert fit.steps == paper.steps and fit.source_schema == paper.source_schema
    rows = {}
    for e in fit.entries:
        rows.setdefault(e.source, {})[e.control] = e.offset
    # FaceShift's right blink closes the character's right lid (the paper's add-on: the left),
    # at full travel of the compressed slider (log_3.5(1 + d) = 0.25)
    assert set(rows["EyeBlink_R"]) == {"PUpLid_R"}
    assert rows["EyeBlink_R"]["PUpLid_R"][2] == pytest.approx(compress_inverse(0.25), abs=2e-3)
    # the smile no longer raises the upper lip and shrugs the lower one (the paper's smirk)
    assert set(rows["MouthSmile_L"]) <= {"PMouth_L", "PCheek_L"}
    poses = standard_poses()
    before = mapping_error(paper, poses=poses, model=model)
    after = mapping_error(fit, poses=poses, model=model)
    assert after.overall["mean_mm"] < 0.5 * before.overall["mean_mm"]
    # keeping the swap fits each channel to the other side's shape: further from the direct face
    kept = refit(paper, model, sides="base")
    assert {e.control for e in kept.entries if e.source == "EyeBlink_R"} == {"PUpLid_L"}
    swapped = mapping_error(kept, poses=poses, model=model)
    assert after.overall["mean_mm"] < 0.6 * swapped.overall["mean_mm"]
    shipped = load_mapping("paper-fit")
    key = {(e.source, e.control): e.offset for e in shipped.entries}
    again = {(e.source, e.control): e.offset for e in fit.entries}
    assert key.keys() == again.keys()
    assert max(abs(a - b) for k in key for a, b in zip(key[k], again[k], strict=True)) < 1e-3
    with pytest.raises(MappingError, match="sides"):
        refit(paper, model, sides="mirror")


def test_refit_of_an_unmirrored_mapping_stays_on_its_side(model):
    from facecast.retarget.solve import refit

    fit = refit("auto", model)
    rows = {(e.source, e.control) for e in fit.entries}
    assert ("eyeBlinkLeft", "PUpLid_L") in rows and ("eyeBlinkLeft", "PUpLid_R") not in rows
    # auto is already the geometric optimum: re-solving its own support changes nothing much
    a = mapping_error("auto", model=model).overall["mean_mm"]
    b = mapping_error(fit, model=model).overall["mean_mm"]
    assert b == pytest.approx(a, rel=0.1)
