"""The judge's benchmark: re-tracking speed (video decoding included) and how the demo take reads.

Speed, on one core (the process pinned with ``sched_setaffinity`` before MediaPipe starts its
threads): frames/s of :func:`facecast.sources.mediapipe.read_video` on a rendered take at 320×240
and 640×480 (the tracker created and the video opened inside the timing; the one-off imports
before it), against the tracker alone on the same frames already decoded (the baseline, same
run; both must see the same weights, mean difference below 0.01), and OpenCV's decoding alone.
Each is one timed pass over the same video. Target (issue 11): ≥ 60 frames/s at 640×480 on one core.

Reading: two takes — the demo performance (the six EMFACS emotions, 409 frames at 30 fps) and a
held-out one nothing was tuned on (``facecast.demo.performance.held_out``: another order, 80 %
intensity, other timing, tracker noise, a gaze three times as wide) — each baked with the
``paper``, ``paper-fit`` and ``auto`` mappings and rendered through the face board, and rendered
``--direct`` (the tracker's weights on the shapes, no mapping or rig), all with Workbench at
320×240 through the bpy 4.5 wheel, and the default mapping's bake again at 640×480 (``facecast
render``'s own size; the demo's is also the render-speed figure), then re-tracked: faces
detected, mean r over the moving channels, the same without the channels the tracker cannot see
on the shapes (``eval retrack --calibration`` with ``benchmarks/calibration-shapes.json``, which
``benchmarks/calibrate.py --write-readme`` keeps), the gaze's r (the eyeLook channels; and on the
frames where the take's eyes are open, blinks left out), emotions recognised of 6, the virtual
respondent's J against the ideal table, and what the rig costs (mean r rig / direct, at
320×240).

Usage: ``python benchmarks/retrack.py [--write-readme]``.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import missed, readme_args, render_take, require_blender, write_readme_block

#: what the tracker sees of each channel moved alone on the shapes (benchmarks/calibrate.py)
CALIBRATION = Path(__file__).resolve().parent / "calibration-shapes.json"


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
    import numpy as np

    seen = []
    with Tracker() as tracker:
        seen.append(tracker.track(frames[0], 0)[0])  # first frame: graph warm-up, not timed
        t = time.perf_counter()
        for i, rgb in enumerate(frames[1:], start=1):
            seen.append(tracker.track(rgb, round(i * 1000 / 30))[0])
        alone = (len(frames) - 1) / (time.perf_counter() - t)
    # both sides saw the same faces: the same frames, the same weights (to the tracker's noise)
    gap = float(np.abs(np.array(seen) - batch.weights[: len(seen)]).mean())
    assert len(seen) == len(batch) and gap < 0.01, f"{len(seen)} vs {len(batch)} frames, {gap}"
    return {"frames": len(batch), "full": full, "tracker": alone, "decode": decode}


MAPPINGS = ("paper", "paper-fit", "auto")
NAMES = {"paper": "`paper`", "paper-fit": "`paper-fit`", "auto": "`auto`", "direct": "`--direct`"}
BIG = "big"  # the default mapping rendered at 640×480


def judge_take(tmp: Path, name: str, batch, segments) -> tuple[dict, dict, float]:
    """Bake ``batch`` with every mapping, render each and the direct render at 320×240 and the
    default mapping at 640×480, and re-track them; returns ({kind: report}, {kind: (take,
    video)}, the 640×480 render's frames/s)."""
    from facecast.pipeline import bake_take, retrack
    from facecast.retarget import DEFAULT_MAPPING
    from facecast.takes import Take

    labels = [[s.start, s.end, s.emotion] for s in segments]
    raw = tmp / f"{name}.fctake"
    Take.from_frames(batch, meta={"labels": labels}).save(raw)
    videos = {}
    for mapping in MAPPINGS:
        take = tmp / f"{name}_{mapping}.fctake"
        bake_take(raw, 30.0, mapping, output=take)
        videos[mapping] = (take, tmp / f"{name}_{mapping}.mp4")
    videos["direct"] = (videos["paper"][0], tmp / f"{name}_direct.mp4")
    for kind, (take, video) in videos.items():
        secs = render_take(take, video, "320x240", direct=kind == "direct")
        print(f"{name}: rendered {kind} at 320x240 in {secs:.0f} s", flush=True)
    videos[BIG] = (videos[DEFAULT_MAPPING][0], tmp / f"{name}_{DEFAULT_MAPPING}_640.mp4")
    big_secs = render_take(videos[BIG][0], videos[BIG][1], "640x480")
    print(f"{name}: rendered {DEFAULT_MAPPING} at 640x480 in {big_secs:.0f} s", flush=True)
    reports = {}
    for kind, (take, video) in videos.items():
        r = reports[kind] = retrack(video, take, calibration=CALIBRATION)
        print(f"{name} {kind}: detected {r.detected:.2f}, mean r {r.mean_r:.3f} (seen "
              f"{r.mean_r_seen:.3f}), gaze r "
              f"{r.gaze_r:.3f} (open {r.gaze_r_open:.3f}), recognised {r.recognised}/6 "
              f"{r.emotions}, J {r.jaccard:.3f}",
              flush=True)  # fmt: skip
    return reports, videos, reports[BIG].frames / big_secs


def _unseen(results: dict) -> list[str]:
    """The channels left out of any row's second mean, in the order the rows name them."""
    out: list[str] = []
    for rows in results.values():
        for r in rows.values():
            out += [c for c in r.unseen if c not in out]
    return out


def main() -> None:
    args = readme_args(__doc__)
    from facecast.demo.performance import held_out, six_emotions
    from facecast.retarget import DEFAULT_MAPPING

    require_blender()
    if not CALIBRATION.is_file():
        raise SystemExit(f"no {CALIBRATION}: run benchmarks/calibrate.py --write-readme first")
    speeds, results = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, make in (("demo", six_emotions), ("held-out", held_out)):
            results[name], videos, fps = judge_take(tmp, name, *make())
            if name == "demo":
                small, big, render_fps = videos["paper"][1], videos[BIG][1], fps
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core from here on
        for label, video in (("320×240", small), ("640×480", big)):
            speeds[label] = speed(video)
            s = speeds[label]
            print(f"{label}: {s['full']:.0f} frames/s (tracker alone {s['tracker']:.0f}, "
                  f"decode alone {s['decode']:.0f})", flush=True)  # fmt: skip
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
        "| take (Workbench, 320×240 unless named) | driven by | faces detected | mean r "
        "(channels) | mean r without the unseen (channels) | gaze r (eyeLook) | gaze r, eyes "
        "open | emotions recognised of 6 | virtual respondent J | mean r rig / direct |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for take, rows in results.items():
        for kind, r in rows.items():
            cost = "—" if kind in ("direct", BIG) else f"{r.mean_r / rows['direct'].mean_r:.2f}×"
            label = f"{take}, 640×480" if kind == BIG else take
            driven = NAMES[DEFAULT_MAPPING if kind == BIG else kind]
            lines.append(
                f"| {label} | {driven} | {r.detected:.2f} | {r.mean_r:.3f} "
                f"({len(r.channels)}) | {r.mean_r_seen:.3f} ({len(r.channels) - len(r.unseen)}) "
                f"| {r.gaze_r:.3f} | {r.gaze_r_open:.3f} | {r.recognised} "
                f"(missed: {missed(r)}) | {r.jaccard:.3f} | {cost} |"
            )
    lines += [
        "",
        f"Without the unseen: the moving channels that `eval calibrate` on the shapes "
        f"found unseen ({CALIBRATION.name}: {', '.join(_unseen(results))}) left out.",
    ]
    for take, rows in results.items():
        blind = sorted(c for c, v in rows["direct"].channels.items() if v["r"] < 0.3)
        lines += ["", f"{take}: channels the tracker does not follow even on the direct render "
                  f"(r < 0.3): {', '.join(blind) or 'none'}."]  # fmt: skip
    lines += ["", f"Workbench at 640×480 through `facecast render` (the demo, "
              f"`{DEFAULT_MAPPING}`), start-up and encoding included: {render_fps:.1f} frames/s "
              f"(target ≥ 2)."]  # fmt: skip
    print("\n".join(lines))
    print(json.dumps({k: v for k, v in speeds.items()}))
    if args.write_readme:
        write_readme_block("retrack", lines)


if __name__ == "__main__":
    main()
