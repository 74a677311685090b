"""Is a channel the judge cannot see on facecast's character invisible to the judge on a scanned
human face too? ``eval calibrate``'s take (each ARKit channel alone, 0 → 1 → 0) played on the
ICT FaceKit's face model instead, rendered the same way (Workbench, 320×240, the face filling
the frame) and re-tracked by the same MediaPipe reading
(``facecast.evaluation.retrack.visibility``).

The ICT FaceKit (USC Institute for Creative Technologies, MIT licence,
github.com/ICT-VGL/ICT-FaceKit) is a morphable face registered to light-stage scans of real
people, with ARKit-named expression shapes. It is not on a package registry, so this is a tool
and not a test: pass a local checkout. Nothing of it is copied into facecast; the tool reads its
OBJ files where they are.

Usage: ``python tools/judge_reference_face.py ICT_FACEKIT_DIR [--channels a,b] [--compare]``
(``--compare``: the same channels through ``facecast eval calibrate`` on the CC0 character beside
it). Needs the bpy wheel (``make blender-env``) and MediaPipe.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BLENDER = ROOT / ".venv-blender" / "bin" / "python"
#: ICT FaceKit vertex ranges (its README): face and head/neck, and the two eyeballs (sclera then
#: iris, 770 + 800 vertices each).
SKIN_END = 11248
EYES = ((21451, 22221, 23021), (23021, 23791, 24591))
FPS = 10.0  # the calibration take's rate, as eval calibrate's


def read_obj(path: Path, faces: bool = False):
    verts, polys = [], []
    for line in path.read_text("utf-8").splitlines():
        if line.startswith("v "):
            verts.append(line.split()[1:4])
        elif faces and line.startswith("f "):
            polys.append([int(t.split("/")[0]) - 1 for t in line.split()[1:]])
    v = np.array(verts, dtype=np.float64)
    return (v, polys) if faces else v


def ict_files(channel: str, folder: Path) -> list[Path]:
    """The ICT shapes that make one ARKit channel: ``eyeBlinkLeft`` → ``eyeBlink_L``; a channel
    ICT splits in two (``browInnerUp``, ``cheekPuff``) → both halves; ``jawLeft`` as it is."""
    for side, tag in (("Left", "_L"), ("Right", "_R")):
        if channel.endswith(side) and (folder / f"{channel[: -len(side)]}{tag}.obj").is_file():
            return [folder / f"{channel[: -len(side)]}{tag}.obj"]
    if (folder / f"{channel}.obj").is_file():
        return [folder / f"{channel}.obj"]
    halves = [folder / f"{channel}_{t}.obj" for t in "LR"]
    return halves if all(p.is_file() for p in halves) else []


def prepare(ict: Path, channels, out: Path):
    """Write the neutral mesh, the kept faces, each channel's offsets and the take's weights;
    returns the channels ICT has, those it has not, and the calibration take."""
    from facecast.demo.performance import calibration

    folder = ict / "FaceXModel"
    neutral, polys = read_obj(folder / "generic_neutral_mesh.obj", faces=True)
    kept = [c for c in channels if ict_files(c, folder)]
    missing = [c for c in channels if c not in kept]
    batch, _ = calibration(FPS, channels=tuple(kept))
    keep = [
        p for p in polys
        if max(p) < SKIN_END or any(lo <= min(p) and max(p) < hi for lo, _, hi in EYES)
    ]  # fmt: skip
    offsets = np.stack(
        [sum(read_obj(f) - neutral for f in ict_files(c, folder)) for c in kept]
    ).astype(np.float32)
    weights = batch.weights_in("arkit52")
    from facecast.channels import get_schema

    idx = get_schema("arkit52").index
    np.savez(
        out / "face.npz",
        neutral=neutral.astype(np.float32),
        faces=np.array([p + [-1] * (4 - len(p)) for p in keep], np.int32),
        offsets=offsets,
        weights=weights[:, [idx[c] for c in kept]].astype(np.float32),
        names=np.array(kept),
    )
    return kept, missing, batch


def magnitudes(ict: Path, channels) -> dict[str, tuple[float, float]]:
    """Each channel's largest vertex offset in interocular distances, (ICT, facecast's CC0): how
    strong each face's shape is, in the face's own size (ICT: the eyeball centres; CC0: the
    eye joints)."""
    from facecast.character.assets import load_assets

    folder = ict / "FaceXModel"
    neutral = read_obj(folder / "generic_neutral_mesh.obj")
    ipd = np.linalg.norm(neutral[EYES[0][0] : EYES[0][1]].mean(0) - neutral[EYES[1][0] : EYES[1][1]]
                         .mean(0))  # fmt: skip
    a = load_assets()
    ipd_cc0 = float(np.linalg.norm(a.eye_centres[0] - a.eye_centres[1]))
    out = {}
    for c in channels:
        files = ict_files(c, folder)
        if not files or c not in a.shape_names:
            continue
        d = sum(read_obj(f) - neutral for f in files)[:SKIN_END]
        _, cc0 = a.shape(c)
        out[c] = (float(np.linalg.norm(d, axis=1).max() / ipd),
                  float(np.linalg.norm(cc0, axis=1).max() / ipd_cc0))  # fmt: skip
    return out


def render(out: Path, size: tuple[int, int]) -> None:  # runs under the bpy wheel
    import bpy  # noqa: TID251 (this half runs under the bpy wheel; the core never imports it)

    d = np.load(out / "face.npz")
    v = d["neutral"]
    faces = [[i for i in f if i >= 0] for f in d["faces"]]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    me = bpy.data.meshes.new("ict")
    me.from_pydata(v.tolist(), [], faces)
    me.update()
    ob = bpy.data.objects.new("ict", me)
    scene = bpy.context.scene
    scene.collection.objects.link(ob)
    colours = {"skin": (0.72, 0.55, 0.47, 1), "sclera": (0.92, 0.91, 0.88, 1),
               "iris": (0.16, 0.10, 0.06, 1)}  # fmt: skip
    for name, rgba in colours.items():
        m = bpy.data.materials.new(name)
        m.diffuse_color = rgba
        me.materials.append(m)
    eyes = []
    for lo, iris_lo, hi in EYES:
        c = v[lo:iris_lo].mean(axis=0)
        r = np.linalg.norm(v[iris_lo:hi, :2] - c[:2], axis=1).max()
        eyes.append((lo, hi, c, r))
    for p in me.polygons:
        p.use_smooth = True
        i = p.vertices[0]
        p.material_index = 0
        for lo, hi, c, r in eyes:
            if lo <= i < hi:  # the cornea's bulge covers the iris: paint it where the iris is
                q = v[list(p.vertices)].mean(axis=0)
                front = q[2] > c[2] and np.linalg.norm(q[:2] - c[:2]) < 0.95 * r
                p.material_index = 2 if front else 1
    ob.shape_key_add(name="Basis")
    w = d["weights"]
    for k, name in enumerate(d["names"]):
        key = ob.shape_key_add(name=str(name))
        key.data.foreach_set("co", (v + d["offsets"][k]).ravel())
        for f in range(len(w)):
            key.value = float(w[f, k])
            key.keyframe_insert("value", frame=f + 1)
    scene.frame_start, scene.frame_end = 1, len(w)
    face = v[:9409]  # the ICT "face area"
    height = np.ptp(face[:, 1])
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    cam.data.lens = 85.0
    cam.data.clip_end = 10000.0
    distance = 0.72 * height * cam.data.lens / cam.data.sensor_width * size[0] / size[1]
    cam.location = (float(face[:, 0].mean()), float(face[:, 1].mean()), float(face[:, 2].max()
                    + distance))  # fmt: skip
    scene.camera = cam
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "MATERIAL"
    scene.view_settings.view_transform = "Standard"
    scene.world = bpy.data.worlds.new("world")
    scene.world.color = (0.35, 0.35, 0.35)
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(out / "frames" / "frame_")
    bpy.ops.render.render(animation=True)


def track(out: Path, reference):
    """Encode the rendered frames and read them against the calibration take."""
    from facecast.evaluation.retrack import visibility
    from facecast.sources.mediapipe import read_video
    from facecast.video import encode_frames

    video = encode_frames(sorted((out / "frames").glob("frame_*.png")), FPS, out / "ict.mp4")
    return visibility(read_video(str(video)), reference)


def main() -> None:
    if "--render" in sys.argv:  # the Blender half
        i = sys.argv.index("--render")
        render(Path(sys.argv[i + 1]), (int(sys.argv[i + 2]), int(sys.argv[i + 3])))
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ict", type=Path, help="a checkout of github.com/ICT-VGL/ICT-FaceKit")
    ap.add_argument("--channels", default=None, help="ARKit channels (default: calibrate's 43)")
    ap.add_argument("--compare", action="store_true", help="facecast's own character beside it")
    ap.add_argument("--keep", type=Path, default=None, help="keep the frames and video here")
    args = ap.parse_args()
    from facecast.demo.performance import calibration

    if not (args.ict / "FaceXModel" / "generic_neutral_mesh.obj").is_file():
        raise SystemExit(f"{args.ict}: not an ICT FaceKit checkout (no FaceXModel/)")
    if args.channels:
        channels = tuple(args.channels.split(","))
    else:
        channels = tuple(p.channel for p in calibration()[1])
    with tempfile.TemporaryDirectory() as tmp:
        out = args.keep or Path(tmp)
        (out / "frames").mkdir(parents=True, exist_ok=True)
        kept, missing, batch = prepare(args.ict, channels, out)
        subprocess.run([str(BLENDER), __file__, "--render", str(out), "320", "240"], check=True,
                       capture_output=True)  # fmt: skip
        ict = track(out, batch)
        ours = None
        if args.compare:
            from facecast.app import calibrate

            os.environ.setdefault("FACECAST_BLENDER_PYTHON", str(BLENDER))
            ours = calibrate(out / "cc0", channels=tuple(kept), fps=FPS)
    head = "| channel | ICT FaceKit: r | response | verdict | also rose |"
    lines = [head + (" facecast (CC0): r | response | verdict |" if ours else ""),
             "|---|---|---|---|---|" + ("---|---|---|" if ours else "")]  # fmt: skip
    for name in kept:
        c = ict.channels.get(name)
        if c is None:
            continue
        also = ", ".join(f"{k} {v:.2f}" for k, v in c["also"].items()) or "—"
        row = f"| {name} | {c['r']:+.2f} | {c['response']:.2f} | {c['verdict']} | {also} |"
        if ours:
            o = ours.channels.get(name, {})
            row += f" {o.get('r', 0):+.2f} | {o.get('response') or 0:.2f} | {o.get('verdict')} |"
        lines.append(row)
    summary = (f"ICT FaceKit: {len(ict.verdicts('seen'))} seen, {len(ict.verdicts('faint'))} "
               f"faint, {len(ict.verdicts('unseen'))} unseen of {len(ict.channels)} (faces "
               f"detected {ict.detected:.0%})")  # fmt: skip
    if ours:
        summary += (
            f"; facecast's CC0 character: {len(ours.verdicts('seen'))} seen, "
            f"{len(ours.verdicts('faint'))} faint, {len(ours.verdicts('unseen'))} unseen"
        )
    if missing:
        summary += f"; no ICT shape for {', '.join(missing)}"
    print("\n".join(lines))
    print()
    print(summary + ".")
    print()
    print("| channel | largest offset, interocular distances: ICT | CC0 | ICT / CC0 |")
    print("|---|---|---|---|")
    for name, (a, b) in magnitudes(args.ict, kept).items():
        print(f"| {name} | {a:.3f} | {b:.3f} | {a / b:.2f} |")


if __name__ == "__main__":
    main()
