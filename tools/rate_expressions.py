"""A second judge of how a rendered take reads: a facial-expression classifier trained on
photographs of people, asked which of seven classes (the six emotions and neutral) each labelled
segment's frames show.

``facecast eval retrack`` judges a render by re-tracking it into ARKit weights and comparing the
reading with the emotion prototypes; this tool asks a classifier that never sees ARKit weights:
face-api.js's expression net (Vincent Mühler's face-api.js as maintained by Vladimir Mandic,
``@vladmandic/face-api`` on npm, MIT; its model files ship in the package), run in Chromium
through Playwright on TensorFlow.js's WebAssembly backend (``@tensorflow/tfjs-backend-wasm``,
Apache-2.0; about 0.7 s a frame here, ten times faster than its WebGL on Chromium's software
GL). Its classes: neutral, happy, sad, angry, fearful, disgusted, surprised.

Frames are taken from the middle half of each labelled segment (the take's ``labels``, as the
judge reads them), every ``--every``-th one; the segment's reading is the mean of its frames'
probabilities. A tool, not a test: a single model's opinion, trained on photographs, not a
measure of the character facecast could assert thresholds on.

Usage: ``python tools/rate_expressions.py VIDEO_OR_FRAMES TAKE [--every 3] [--json]``. Needs
Chromium (``make debian-packages``) and ``tools/node`` (``make node-tools``).
"""

from __future__ import annotations

import argparse
import base64
import io
import json
import shutil
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FACE_API = ROOT / "tools" / "node" / "node_modules" / "@vladmandic" / "face-api"
TFJS_WASM = ROOT / "tools" / "node" / "node_modules" / "@tensorflow" / "tfjs-backend-wasm"
#: the classifier's class for each of the paper's emotions
CLASS = {"happiness": "happy", "anger": "angry", "disgust": "disgusted", "surprise": "surprised",
         "fear": "fearful", "sadness": "sad"}  # fmt: skip
HOST = "http://face-api.local/"
PAGE = f"""<!doctype html><meta charset="utf-8"><script src="{HOST}dist/face-api.js"></script>
<script>
window.setup = async (backend) => {{
  if (backend === "wasm") faceapi.tf.setWasmPaths("{HOST}wasm/");
  await faceapi.tf.setBackend(backend);
  await faceapi.tf.ready();
  await faceapi.nets.ssdMobilenetv1.loadFromUri("{HOST}model");
  await faceapi.nets.faceLandmark68Net.loadFromUri("{HOST}model");
  await faceapi.nets.faceExpressionNet.loadFromUri("{HOST}model");
  return faceapi.tf.getBackend();
}};
window.rate = async (url) => {{
  const img = new Image(); img.src = url; await img.decode();
  const options = new faceapi.SsdMobilenetv1Options({{minConfidence: 0.2}});
  const r = await faceapi.detectSingleFace(img, options).withFaceLandmarks()
    .withFaceExpressions();
  return r ? Object.assign({{}}, r.expressions) : null;
}};
</script>"""


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def missing() -> str | None:
    """What the tool needs and this machine lacks, as one line (None: nothing)."""
    for need in (FACE_API / "dist" / "face-api.js", TFJS_WASM / "dist" / "tfjs-backend-wasm.wasm"):
        if not need.is_file():
            return f"{need}: not installed (make node-tools)"
    if chromium() is None:
        return "chromium: not installed (make debian-packages)"
    return None


def video_rate(source: Path) -> float | None:
    """A video's frame rate; None for a folder of ``frame_*.png``."""
    if source.is_dir():
        return None
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(source))
    try:
        return float(next(gen)["fps"])
    finally:
        gen.close()


def frames_at(source: Path, wanted: set[int]) -> dict[int, np.ndarray]:
    """The RGB frames of a video or a folder of ``frame_*.png`` at the indices ``wanted`` (the
    others are decoded and dropped, or not opened)."""
    from PIL import Image

    if source.is_dir():
        files = sorted(source.glob("frame_*.png"))
        return {i: np.asarray(Image.open(files[i]).convert("RGB"))
                for i in sorted(wanted) if i < len(files)}  # fmt: skip
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(source))
    w, h = next(gen)["size"]
    return {i: np.frombuffer(f, np.uint8).reshape(h, w, 3)
            for i, f in enumerate(gen) if i in wanted}  # fmt: skip


def data_url(rgb: np.ndarray) -> str:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, "PNG")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def serve(route) -> None:
    """The page's own files from the installed npm package; nothing else is fetched."""
    rel = route.request.url[len(HOST) :].split("?")[0]
    base = FACE_API
    if rel.startswith("wasm/"):
        base, rel = TFJS_WASM / "dist", rel[len("wasm/") :]
    path = (base / rel).resolve()
    if not path.is_file() or base.resolve() not in path.parents:
        route.fulfill(status=404, body="")
        return
    kind = {".js": "application/javascript", ".wasm": "application/wasm"}.get(
        path.suffix, "application/octet-stream"
    )
    route.fulfill(status=200, body=path.read_bytes(), headers={"Content-Type": kind})


def rate(source: Path, take: Path, every: int = 3, backend: str = "wasm") -> list[dict]:
    from playwright.sync_api import sync_playwright

    from facecast.evaluation.retrack import take_labels
    from facecast.takes import load_take

    loaded = load_take(take)
    labels = take_labels(loaded.meta)
    if not labels:
        raise SystemExit(f"{take}: the take carries no emotion labels")
    fps = video_rate(source)
    if fps is None:  # a folder of frames: the take's rate (baked, or its frames' spacing)
        t = loaded.frames.time
        fps = loaded.curves.fps if loaded.curves is not None else 1.0 / float(np.median(np.diff(t)))
    picks = []
    for lab in labels:  # the middle half of each segment
        quarter = (lab.end - lab.start) / 4
        first, last = round((lab.start + quarter) * fps), round((lab.end - quarter) * fps)
        picks.append(range(max(first, 0), last + 1, every))
    frames = frames_at(source, {i for r in picks for i in r})
    out = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium(),
                                    args=["--no-sandbox", "--disable-gpu"])  # fmt: skip
        page = browser.new_page()
        page.route(f"{HOST}**", serve)
        page.route("http://page.local/", lambda r: r.fulfill(status=200, body=PAGE,
                                                             content_type="text/html"))  # fmt: skip
        page.goto("http://page.local/")
        page.evaluate("setup", backend)
        for lab, wanted in zip(labels, picks, strict=True):
            picked = [i for i in wanted if i in frames]
            read = [page.evaluate("rate", data_url(frames[i])) for i in picked]
            seen = [r for r in read if r]
            seg = {"emotion": lab.emotion, "frames": len(picked), "detected": len(seen)}
            if seen:
                mean = {k: float(np.mean([r[k] for r in seen])) for k in seen[0]}
                top = max(mean, key=mean.get)
                seg.update(reading={k: round(v, 3) for k, v in mean.items()}, top=top,
                           recognised=top == CLASS[lab.emotion])  # fmt: skip
            out.append(seg)
        browser.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("video", type=Path, help="the rendered take (.mp4) or a folder of frame_*.png")
    ap.add_argument("take", type=Path, help="the take it was rendered from (its labels)")
    ap.add_argument("--every", type=int, default=3, help="every n-th frame of a segment")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    for path in (args.video, args.take):
        if not path.exists():
            raise SystemExit(f"{path}: no such file or folder")
    if missing():
        raise SystemExit(missing())
    if args.every < 1:
        raise SystemExit(f"--every must be 1 or more (not {args.every})")
    from facecast.errors import FacecastError

    try:
        segments = rate(args.video, args.take, args.every)
    except FacecastError as e:  # an unreadable take: one line, no traceback
        raise SystemExit(f"error: {e}") from None
    if args.json:
        json.dump(segments, sys.stdout, indent=1)
        print()
        return
    for s in segments:
        if "top" not in s:
            print(f"{s['emotion']:10s} no face detected in {s['frames']} frames")
            continue
        best = sorted(s["reading"].items(), key=lambda kv: -kv[1])[:3]
        mark = "yes" if s["recognised"] else "no "
        print(f"{s['emotion']:10s} {mark} " + "  ".join(f"{k} {v:.2f}" for k, v in best))
    n = sum(bool(s.get("recognised")) for s in segments)
    print(f"recognised {n} of {len(segments)}")


if __name__ == "__main__":
    main()
