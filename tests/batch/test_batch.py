"""``facecast batch`` on a real Dask scheduler with two worker processes on loopback (started
here with Dask's own ``dask scheduler`` and ``dask worker``, every process killed at the end):
takes made from a seed drawn at run time (so nothing can be tuned to them) through every step,
checked against the same steps run here in one process; a rerun that does no work; a worker
killed mid-batch; a bad take among good ones; manifests that cannot run."""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed", reason="the batch extra (Dask distributed) is not installed")

from facecast.anim.ops import baked, sampled_table
from facecast.demo.performance import EMOTIONS, six_emotions
from facecast.formats import import_take
from facecast.formats.llfcsv import write_llf_csv
from facecast.takes import Take, load_take
from tests.blender.conftest import VERSIONS, blender_jobs_of
from tests.conftest import running

pytestmark = pytest.mark.xdist_group("dask")  # one cluster for the tests of this file

BLENDER = VERSIONS["4.5"]


class DaskCluster:
    """``dask scheduler`` on a free loopback port and ``dask worker`` processes (no nanny: one
    process each, so killing it kills the worker)."""

    def __init__(self, folder: Path, workers: int = 2) -> None:
        self.folder = folder
        self.dask = str(Path(sys.executable).with_name("dask"))
        self.env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(BLENDER)}
        info = folder / "scheduler.json"
        self.procs: list[subprocess.Popen] = []
        self.scheduler = self._start(
            [self.dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(info)], "scheduler"
        )  # fmt: skip
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        self.address = json.loads(info.read_text())["address"]
        self.workers = [self.add_worker(f"w{i}") for i in range(workers)]
        self.wait_for(workers)

    def _start(self, cmd: list[str], name: str) -> subprocess.Popen:
        log = open(self.folder / f"{name}.log", "wb")  # the process's; closed below
        p = subprocess.Popen(cmd, stdout=log, stderr=log, env=self.env)
        log.close()
        self.procs.append(p)
        return p

    def add_worker(self, name: str) -> subprocess.Popen:
        return self._start(
            [self.dask, "worker", self.address, "--nworkers", "1", "--nthreads", "1",
             "--no-nanny", "--no-dashboard", "--host", "127.0.0.1", "--name", name], name
        )  # fmt: skip

    def wait_for(self, n: int) -> None:
        from distributed import Client

        with Client(self.address, timeout="30s") as c:
            c.wait_for_workers(n, timeout=60)

    def close(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.kill()
        for p in self.procs:
            p.wait(timeout=30)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    if not BLENDER.exists():
        pytest.skip("the bpy 4.5 wheel is not installed (make blender-env): the render step")
    c = DaskCluster(tmp_path_factory.mktemp("dask"))
    yield c
    c.close()


def make_takes(folder: Path, n: int, seed: int) -> list[Path]:
    """``n`` short performances (one or two emotions each, random timing, intensity and
    noise) from ``seed``; every fifth as a Live Link Face take CSV, the others as takes."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    paths = []
    for i in range(n):
        order = tuple(rng.choice(EMOTIONS, int(rng.integers(1, 3)), replace=False))
        frames, _ = six_emotions(
            onset=rng.uniform(0.04, 0.1), apex=rng.uniform(0.04, 0.12),
            offset=rng.uniform(0.04, 0.1), gap=rng.uniform(0.04, 0.08), order=order,
            intensity=float(rng.uniform(0.5, 1.0)), noise=0.01, rng=rng,
        )  # fmt: skip
        take = Take.from_frames(frames)
        if i % 5 == 4:
            paths.append(write_llf_csv(take, folder / f"take{i:02d}.csv"))
        else:
            paths.append(take.save(folder / f"take{i:02d}.fctake"))
    return paths


MANIFEST = """
takes = ["takes/*"]
output = "out"
[bake]
mapping = "paper-fit"
fps = 30
[simplify]
max_error = 0.01
[export]
formats = ["json", "csv"]
[render]
size = [48, 48]
samples = 0
chunk = {chunk}
[retrack]
"""

# (the glTF export, a second or so a take, has its own tests: JSON stands in for it here)
OUTPUTS = {"take.fctake", "baked.fctake", "simplified.fctake", "export.json", "export.csv",
           "render.mp4", "retrack.json"}  # fmt: skip


def batch(manifest: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "facecast", "batch", str(manifest), "--json",
                           *args], capture_output=True, text=True)  # fmt: skip


def video_frames(path: Path) -> int:
    import imageio_ffmpeg

    return imageio_ffmpeg.count_frames_and_secs(str(path))[0]


def decoded(path: Path) -> np.ndarray:
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return np.stack([np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen])


def same_as_rendered_alone(take: Path, video: Path, folder: Path, env: dict) -> None:
    """``video`` (a batch's render: frame ranges joined, perhaps after other takes in the same
    Blender run) decodes to exactly the frames of this take rendered alone by ``facecast
    render`` and encoded the same way."""
    from facecast.video import encode_frames

    r = subprocess.run(
        [sys.executable, "-m", "facecast", "render", str(take), "-o", str(folder), "--size",
         "48x48", "--samples", "0", "--quiet"], capture_output=True, text=True, env=env,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    alone = encode_frames(folder, load_take(take).curves.fps, folder.with_suffix(".mp4"))
    a, b = decoded(video), decoded(alone)
    assert a.shape == b.shape and a.std() > 0
    np.testing.assert_array_equal(a, b)


def check_outputs(out: Path, sources: list[Path], max_error: float) -> None:
    """Every take's outputs are there, complete and right: each beside its record (the hash
    matches), nothing else in the folder (no temporary file, no frame range left), the baked
    take equal to this process's own bake of the source, the simplified one within the bound
    (measured here against the bake at every frame), the video as long as the take, the
    judge's report about that video."""
    import hashlib

    for src in sources:
        d = out / src.stem
        names = {p.name for p in d.iterdir()}
        assert names == OUTPUTS | {f"{n}.record.json" for n in OUTPUTS}, (src, names)
        for name in OUTPUTS:
            rec = json.loads((d / f"{name}.record.json").read_text())
            assert rec["sha256"] == hashlib.sha256((d / name).read_bytes()).hexdigest()
        mine = baked(import_take(src), 30.0, "paper-fit")
        got = load_take(d / "baked.fctake")
        # the same curves (to float32 rounding: a worker may run BLAS on another number of
        # threads, which sums the weights in another order)
        np.testing.assert_allclose(got.curves.y, mine.curves.y, rtol=0, atol=1e-6)
        np.testing.assert_array_equal(got.frames.weights, import_take(src).frames.weights)
        _, full = sampled_table(mine)
        _, simple = sampled_table(load_take(d / "simplified.fctake"))
        assert np.abs(simple[:, 2:] - full[:, 2:]).max() <= max_error + 1e-9
        frames = int(mine.curves.x.max()) + 1
        assert video_frames(d / "render.mp4") == frames
        report = json.loads((d / "retrack.json").read_text())
        assert report["frames"] == frames and report["video"].endswith("render.mp4")
        assert json.loads((d / "export.json").read_text())["curves"]["fps"] == 30


def test_fifty_hidden_seed_takes_through_every_step_and_a_rerun_does_nothing(cluster, tmp_path):
    seed = secrets.randbits(32)
    sources = make_takes(tmp_path / "takes", 50, seed)
    manifest = tmp_path / "batch.toml"
    manifest.write_text(MANIFEST.format(chunk=300))
    r = batch(manifest, "--scheduler", cluster.address)
    assert r.returncode == 0, (seed, r.stderr[-3000:])
    report = json.loads(r.stdout)
    assert (report["done"], report["failed"], report["workers"]) == (50, 0, 2), seed
    assert all(set(t["steps"].values()) == {"done"} for t in report["takes"]), seed
    assert report["takes"][0]["steps"].keys() == {
        "import", "bake", "simplify", "export", "render", "retrack"}  # fmt: skip
    check_outputs(tmp_path / "out", sources, 0.01)
    last = tmp_path / "out" / sources[-1].stem  # rendered in one Blender run after others
    same_as_rendered_alone(last / "simplified.fctake", last / "render.mp4", tmp_path / "alone",
                           cluster.env)  # fmt: skip
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "out").rglob("*")}
    again = batch(manifest, "--scheduler", cluster.address)
    assert again.returncode == 0, again.stderr[-3000:]
    rerun = json.loads(again.stdout)
    assert (rerun["skipped"], rerun["done"]) == (50, 0)
    assert all(set(t["steps"].values()) == {"skipped"} for t in rerun["takes"])
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "out").rglob("*")} == stamps


def test_a_changed_setting_redoes_that_step_and_what_follows_only(tmp_path):
    """On a local cluster (``--workers``, no scheduler given): a new max error redoes simplify
    and the export after it; import and bake stay as they were."""
    sources = make_takes(tmp_path / "takes", 3, secrets.randbits(32))
    manifest = tmp_path / "batch.toml"
    text = MANIFEST.split("[render]")[0]
    manifest.write_text(text)
    assert batch(manifest, "--workers", "1").returncode == 0
    bake_stamp = (tmp_path / "out" / sources[0].stem / "baked.fctake").stat().st_mtime_ns
    manifest.write_text(text.replace("max_error = 0.01", "max_error = 0.02"))
    r = batch(manifest, "--workers", "1")
    assert r.returncode == 0, r.stderr[-3000:]
    for t in json.loads(r.stdout)["takes"]:
        assert t["steps"] == {"import": "skipped", "bake": "skipped", "simplify": "done",
                              "export": "done"}  # fmt: skip
    assert (tmp_path / "out" / sources[0].stem / "baked.fctake").stat().st_mtime_ns == bake_stamp
    rec = json.loads((tmp_path / "out" / sources[0].stem / "simplified.fctake.record.json")
                     .read_text())  # fmt: skip
    assert rec["settings"]["max_error"] == 0.02 and rec["max_error"] <= 0.02


def test_the_judges_calibration_is_an_input_a_new_one_judges_again(cluster, tmp_path):
    """``[retrack] calibration``: the report names the file and leaves out what it found
    unseen; a changed calibration redoes the retrack step and nothing before it."""
    sources = make_takes(tmp_path / "takes", 1, secrets.randbits(32))
    cal = tmp_path / "cal" / "calibration.json"
    cal.parent.mkdir()
    cal.write_text(json.dumps({"channels": {"browInnerUp": {"verdict": "unseen"}}}))
    manifest = tmp_path / "batch.toml"
    manifest.write_text(MANIFEST.format(chunk=300).replace("[export]\nformats = [\"json\", "
                        "\"csv\"]\n", "") + 'calibration = "cal"\n')  # fmt: skip
    r = batch(manifest, "--scheduler", cluster.address)
    assert r.returncode == 0, r.stderr[-3000:]
    report = tmp_path / "out" / sources[0].stem / "retrack.json"
    d = json.loads(report.read_text())
    assert d["calibration"] == str(cal.resolve()) and d["unseen"] is not None
    cal.write_text(json.dumps({"channels": {"browInnerUp": {"verdict": "seen"}}}))
    again = batch(manifest, "--scheduler", cluster.address)
    assert again.returncode == 0, again.stderr[-3000:]
    (t,) = json.loads(again.stdout)["takes"]
    assert t["steps"] == {"import": "skipped", "bake": "skipped", "simplify": "skipped",
                          "render": "skipped", "retrack": "done"}  # fmt: skip
    rec = json.loads(report.with_name("retrack.json.record.json").read_text())
    assert rec["inputs"]["calibration.json"] == hashlib.sha256(cal.read_bytes()).hexdigest()


def test_a_worker_killed_mid_batch_leaves_every_output_complete(tmp_path):
    """A cluster of its own: one worker is killed (SIGKILL) while the takes' frame ranges are
    rendering; the other finishes the batch, and every output is complete and right."""
    if not BLENDER.exists():
        pytest.skip("the bpy 4.5 wheel is not installed (make blender-env): the render step")
    c = DaskCluster(tmp_path)
    try:
        sources = make_takes(tmp_path / "takes", 2, secrets.randbits(32))
        manifest = tmp_path / "batch.toml"
        manifest.write_text(MANIFEST.format(chunk=16))
        cmd = [sys.executable, "-m", "facecast", "batch", str(manifest), "--json",
               "--scheduler", c.address]  # fmt: skip
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        out = tmp_path / "out"
        deadline = time.monotonic() + 300
        victim, jobs = None, []
        while time.monotonic() < deadline and proc.poll() is None:  # a frame range rendering
            if list(out.glob("*/..render-part-*.part/frame_*.png")):
                busy = [(w, blender_jobs_of(w.pid)) for w in c.workers]
                busy = [(w, j) for w, j in busy if j]
                if busy:
                    victim, jobs = busy[0]
                    break
            time.sleep(0.02)
        assert victim is not None, "no worker was seen rendering"
        rendered_before = len(list(out.glob("*/render.mp4")))
        victim.send_signal(signal.SIGKILL)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(running(j) for j in jobs):
            time.sleep(0.05)
        # the killed worker's Blender ends with it (blenderjob.exit_with_parent): left running
        # it went on rendering into the frame range's folder and moved it back in place after
        # the other worker had rendered, joined and removed it
        assert not [j for j in jobs if running(j)], jobs
        stdout, stderr = proc.communicate(timeout=600)
        assert proc.returncode == 0, stderr[-3000:]
        report = json.loads(stdout)
        assert report["failed"] == 0 and report["workers"] == 1
        assert rendered_before < len(sources)  # the kill came before the renders were done
        check_outputs(out, sources, 0.01)
        d = out / sources[0].stem  # its frame ranges joined: the frames of one render
        same_as_rendered_alone(d / "simplified.fctake", d / "render.mp4", tmp_path / "alone",
                               c.env)  # fmt: skip
    finally:
        c.close()


def test_a_bad_take_fails_alone_with_its_name(tmp_path):
    sources = make_takes(tmp_path / "takes", 3, 7)
    (tmp_path / "takes" / "broken.csv").write_text("frame,time,eyeBlinkLeft\n0,zero,0.5\n")
    manifest = tmp_path / "batch.toml"
    manifest.write_text(MANIFEST.split("[export]")[0])
    r = batch(manifest, "--workers", "1")
    assert r.returncode == 1
    report = json.loads(r.stdout)
    by_name = {t["take"]: t for t in report["takes"]}
    bad = by_name.pop("broken")
    assert bad["status"] == "failed" and bad["failed_step"] == "import"
    assert "broken.csv" in bad["error"] and "\n" not in bad["error"]
    assert {t["status"] for t in by_name.values()} == {"done"} and len(by_name) == len(sources)
    assert not (tmp_path / "out" / "broken" / "take.fctake").exists()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("takes = [", "not TOML"),
        (
            'takes = ["takes/*.fctake"]\n[bake]\nmaping = "auto"\n',
            "column 'bake.maping': unknown field",
        ),
        ('takes = ["nothing/*.csv"]\n', "matches no file"),
        ('takes = ["takes/*.fctake"]\n[simplify]\n', "the simplify step needs a [bake] step"),
        ('takes = ["takes/*.fctake"]\n[bake]\n[render]\nsize = [48]\n', "column 'render.size'"),
        ("takes = []\n", "column 'takes': must have at least 1 item"),
        ('takes = ["takes/*.fctake", "other/*.fctake"]\n', "two takes are named"),
        (
            'takes = ["takes/*.fctake"]\n[bake]\n[render]\n[retrack]\ncalibration = "no.json"\n',
            "column 'retrack.calibration': no such calibration 'no.json'",
        ),
        (
            'takes = ["takes/*.fctake"]\n[bake]\n[render]\n[retrack]\ncalibration = "bad.json"\n',
            "column 'retrack.calibration': ",  # and the calibration's own line: below
        ),
    ],
)
def test_a_manifest_that_cannot_run_is_one_line(tmp_path, text, message):
    make_takes(tmp_path / "takes", 1, 3)
    make_takes(tmp_path / "other", 1, 4)
    (tmp_path / "bad.json").write_text('{"channels": {"smile": {"verdict": "seen"}}}')
    manifest = tmp_path / "batch.toml"
    manifest.write_text(text)
    r = subprocess.run([sys.executable, "-m", "facecast", "batch", str(manifest)],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert message in r.stderr and str(manifest) in r.stderr
    if "bad.json" in text:  # the calibration is read before anything runs: what is wrong in it
        assert "bad.json" in r.stderr and "'smile' is not an ARKit channel" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "out").exists()
