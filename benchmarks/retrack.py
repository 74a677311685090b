"""The judge's benchmark: re-tracking speed (video decoding included) and how the demo take reads.

Speed, on one core (the process pinned with ``sched_setaffinity`` before MediaPipe starts its
threads): frames/s of :func:`facecast.sources.mediapipe.read_video` on a rendered take at 320×240
and 640×480 (the tracker created and the video opened inside the timing; the one-off imports
before it), against the tracker alone on the same frames already decoded (the baseline, same
run), and OpenCV's decoding alone. Target (issue 11): ≥ 60 frames/s at 640×480 on one core.

Reading: the demo performance (the six EMFACS emotions, 409 frames at 30 fps) baked with the
``paper`` and ``auto`` mappings and rendered through the face board, and rendered ``--direct``
(the tracker's weights on the shapes, no mapping or rig), all with Workbench at 320×240 through
the bpy 4.5 wheel, then re-tracked: faces detected, mean r over the moving channels, emotions
recognised of 6 and the virtual respondent's J against the ideal table.

Usage: ``python benchmarks/retrack.py [--write-readme]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, write_readme_block

BLENDER = ROOT / ".venv-blender/bin/python"


def render(take: Path, video: Path, size: str, direct: bool = False) -> float:
    cmd = [sys.executable, "-m", "facecast", "render", str(take), "-o", str(video), "--size", size]
    env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(BLENDER)}
    t = time.perf_counter()
    proc = subprocess.run(
        cmd + (["--direct"] if direct else []), capture_output=True, text=True, env=env
    )
    if proc.returncode != 0:
        raise SystemExit(f"render failed: {proc.stderr[-1000:]}")
    return time.perf_counter() - t


def speed(video: Path) -> dict:
    """Frames/s of decoding + tracking, of the tracker alone, of decoding alone (one core)."""
    import cv2

    from facecast.sources.mediapipe import Tracker, read_video

    read_video(str(video), max_frames=3)  # imports and the model file cached: not timed
    t = time.perf_counter()
    batch = read_video(str(video))
    full = len(batch) / (time.perf_counter() - t)
    cap = cv2.VideoCapture(str(video))
    frames = []
    t = time.perf_counter()
    while True:
        ok, bgr = cap.read()
        if not ok:
            break
        frames.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    decode = len(frames) / (time.perf_counter() - t)
    cap.release()
    with Tracker() as tracker:
        tracker.track(frames[0], 0)  # first frame: graph warm-up, not timed
        t = time.perf_counter()
        for i, rgb in enumerate(frames[1:], start=1):
            tracker.track(rgb, round(i * 1000 / 30))
        alone = (len(frames) - 1) / (time.perf_counter() - t)
    return {"frames": len(batch), "full": full, "tracker": alone, "decode": decode}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-readme", action="store_true")
    args = ap.parse_args()
    from facecast.anim.ops import bake_take
    from facecast.demo.performance import six_emotions
    from facecast.evaluation.retrack import retrack
    from facecast.takes import Take

    if not BLENDER.exists():
        raise SystemExit("needs the bpy 4.5 wheel (make blender-env)")
    batch, segments = six_emotions()
    labels = [[s.start, s.end, s.emotion] for s in segments]
    rows, speeds = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        raw = tmp / "demo.fctake"
        Take.from_frames(batch, meta={"labels": labels}).save(raw)
        videos = {}
        for mapping in ("paper", "auto"):
            take = tmp / f"demo_{mapping}.fctake"
            bake_take(raw, 30.0, mapping, output=take)
            videos[mapping] = (take, tmp / f"{mapping}.mp4")
            secs = render(take, videos[mapping][1], "320x240")
            print(f"rendered {mapping} at 320x240 in {secs:.0f} s", flush=True)
        videos["direct"] = (videos["paper"][0], tmp / "direct.mp4")
        secs = render(videos["paper"][0], videos["direct"][1], "320x240", direct=True)
        print(f"rendered --direct at 320x240 in {secs:.0f} s", flush=True)
        big = tmp / "paper640.mp4"
        secs = render(videos["paper"][0], big, "640x480")
        print(f"rendered paper at 640x480 in {secs:.0f} s", flush=True)
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core from here on
        for label, video in (("320×240", videos["paper"][1]), ("640×480", big)):
            speeds[label] = speed(video)
            s = speeds[label]
            print(f"{label}: {s['full']:.0f} frames/s (tracker alone {s['tracker']:.0f}, "
                  f"decode alone {s['decode']:.0f})", flush=True)  # fmt: skip
        for kind, (take, video) in videos.items():
            r = retrack(video, take)
            rows.append((kind, r))
            print(f"{kind}: detected {r.detected:.2f}, mean r {r.mean_r:.3f}, recognised "
                  f"{r.recognised}/6 {r.emotions}, J {r.jaccard:.3f}", flush=True)  # fmt: skip
    lines = [
        "| video (one core) | re-tracking incl. decoding and model loading | "
        "tracker alone (baseline) | ratio | decoding alone | target |",
        "|---|---|---|---|---|---|",
    ]
    for label, s in speeds.items():
        target = "≥ 60 frames/s" if label == "640×480" else "—"
        lines.append(
            f"| {label}, {s['frames']} frames | {s['full']:.0f} frames/s | {s['tracker']:.0f} "
            f"frames/s | {s['full'] / s['tracker']:.2f}× | {s['decode']:.0f} frames/s | {target} |"
        )
    lines += [
        "",
        "| demo take, Workbench 320×240 | faces detected | mean r (channels) | emotions "
        "recognised of 6 | virtual respondent J |",
        "|---|---|---|---|---|",
    ]
    names = {"paper": "mapping `paper`", "auto": "mapping `auto`", "direct": "`--direct`"}
    for kind, r in rows:
        missed = ", ".join(f"{k}→{v}" for k, v in r.emotions.items() if k != v) or "none missed"
        lines.append(
            f"| {names[kind]} | {r.detected:.2f} | {r.mean_r:.3f} ({len(r.channels)}) | "
            f"{r.recognised} ({missed}) | {r.jaccard:.3f} |"
        )
    d = dict(rows)

    def cost(kind: str) -> str:
        r, j = d[kind].mean_r / d["direct"].mean_r, d[kind].jaccard / d["direct"].jaccard
        return f"mean r {r:.2f}×, J {j:.2f}×"

    lines += [
        "",
        f"Rig / direct (what the face board and the mapping cost): `paper` {cost('paper')}; "
        f"`auto` {cost('auto')}.",
    ]
    print("\n".join(lines))
    print(json.dumps({k: v for k, v in speeds.items()}))
    if args.write_readme:
        write_readme_block("retrack", lines)


if __name__ == "__main__":
    main()
