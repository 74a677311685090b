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

With ``--take demo`` or ``--take held-out`` it plays a whole performance instead — the judge
benchmark's two takes (``benchmarks/retrack.py``), every ARKit channel ICT has driven straight
from the take's weights as ``facecast render --direct`` drives the CC0 shapes, the eyeballs
turned by the take's gaze and the lids by ICT's eyeLook shapes, the inside of the mouth, gums,
tongue and teeth painted as facecast paints its own — and re-tracks it with ``facecast eval
retrack``'s comparison: mean r over the moving channels, the emotions recognised, the gaze. It
answers whether issue 12's targets are within this judge's reach on a face built from scans of
real people.

With ``--travel`` it measures how far each ARKit shape at 1 moves the judge's face landmarks
on both faces (the mean travel of the ten MediaPipe landmarks that move most, in interocular
distances, Workbench at 640×480; the CC0 character as its data has it, without
``facecast.character.assets.FACE_UNIT_GAINS``) and prints the ratio and the gain that rule
gives: where the CC0 shape falls short by more than 15 %, a pair's sides by their mean, at most
2.5 — the table ``FACE_UNIT_GAINS`` was made from.

Usage: ``python tools/judge_reference_face.py ICT_FACEKIT_DIR [--channels a,b] [--compare]``
(``--compare``: the same channels through ``facecast eval calibrate`` on the CC0 character beside
it), ``python tools/judge_reference_face.py ICT_FACEKIT_DIR --take demo|held-out [--keep DIR]`` or
``python tools/judge_reference_face.py ICT_FACEKIT_DIR --travel [--keep DIR]``.
Needs the bpy wheel (``make blender-env``) and MediaPipe.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from facecast.character.look import EYE_COLOURS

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


#: What a whole-take render shows besides the eyeballs, from ICT's README (vertex ranges): the
#: face, head and neck; the mouth socket, the gums and tongue and the teeth, in facecast's
#: Workbench paints for the inside of its own mouth (``facecast.character.look``).
PARTS = ((0, SKIN_END, "skin"), (11248, 13294, "mouth"), (14062, 17039, "tongue"),
         (17039, 21451, "teeth"))  # fmt: skip
TAKE_FPS = 30.0  # the judge benchmark's render rate


def take_weights(batch) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The take at ``TAKE_FPS``: (times, (T, 52) ARKit weights, (T, 2, 2) eye turns in degrees,
    [eye][upwards, outwards]). A take whose gaze is in its eye angles gets the eyeLook weights
    ``eval retrack`` reads from them (``facecast.channels.gaze_weights``); the eyeballs turn by
    those weights back into degrees (``GAZE_FULL_DEG`` a full weight)."""
    from facecast.channels import GAZE_CHANNELS, GAZE_FULL_DEG, gaze_weights, get_schema

    names = get_schema("arkit52").channels
    t_ref = batch.time - batch.time[0]
    t = np.arange(int(np.floor(t_ref[-1] * TAKE_FPS + 1e-6)) + 1) / TAKE_FPS
    raw = batch.weights_in("arkit52")
    w = np.stack([np.interp(t, t_ref, raw[:, k]) for k in range(len(names))], axis=1)
    look = [names.index(c) for c in GAZE_CHANNELS]
    if np.ptp(w[:, look], axis=0).max() < 0.1 and np.ptp(batch.eyes) > 0.5:
        eyes = np.stack([np.interp(t, t_ref, batch.eyes[:, k]) for k in range(4)], axis=1)
        for c, v in gaze_weights(eyes).items():
            w[:, names.index(c)] = v

    def col(name):
        return w[:, names.index(name)]

    turn = np.stack([np.stack([col(f"eyeLookUp{s}") - col(f"eyeLookDown{s}"),
                               col(f"eyeLookOut{s}") - col(f"eyeLookIn{s}")], axis=1)
                     for s in ("Left", "Right")], axis=1) * GAZE_FULL_DEG  # fmt: skip
    return t, w, turn


def sphere_centre(points: np.ndarray) -> np.ndarray:
    """The centre of the sphere fitted to ``points`` (least squares): ICT's sclera is denser at
    the front, so its mean is not the eyeball's centre."""
    a = np.c_[2 * points, np.ones(len(points))]
    return np.linalg.lstsq(a, (points**2).sum(axis=1), rcond=None)[0][:3]


def eye_paint(v: np.ndarray, faces, centre: np.ndarray) -> np.ndarray:
    """Each eyeball polygon's paint (an index into ``EYE_COLOURS``) by its angle from the eye's
    forward axis (+z), at facecast's own angular radii (``facecast.character.look``). ICT's iris
    layer is a whole sphere under the cornea's, so the angle paints both."""
    from facecast.character.look import IRIS_DEG, LIMBUS_DEG, PUPIL_DEG

    out = np.zeros(len(faces), np.int32)
    for k, f in enumerate(faces):
        d = v[[i for i in f if i >= 0]].mean(axis=0) - centre
        angle = np.degrees(np.arccos(np.clip(d[2] / np.linalg.norm(d), -1.0, 1.0)))
        out[k] = int(np.searchsorted((PUPIL_DEG, IRIS_DEG, LIMBUS_DEG), angle, side="right"))
        out[k] = 3 - out[k]  # pupil 3, iris 2, limbus 1, sclera 0 (EYE_COLOURS' order)
    return out


def prepare_take(ict: Path, batch, out: Path) -> list[str]:
    """Write the mesh (skin, inside of the mouth, eyeballs), every ARKit channel ICT has and the
    take's weights and eye turns at ``TAKE_FPS``; returns the channels ICT lacks."""
    from facecast.channels import get_schema

    folder = ict / "FaceXModel"
    neutral, polys = read_obj(folder / "generic_neutral_mesh.obj", faces=True)
    names = get_schema("arkit52").channels
    kept = [c for c in names if ict_files(c, folder)]
    _, w, turn = take_weights(batch)
    faces, parts = [], []
    for p in polys:
        for k, (lo, hi, _) in enumerate(PARTS):
            if lo <= min(p) and max(p) < hi:
                faces.append(p + [-1] * (4 - len(p)))
                parts.append(k)
                break
    eye_faces = [[p + [-1] * (4 - len(p)) for p in polys if lo <= min(p) and max(p) < hi]
                 for lo, _, hi in EYES]  # fmt: skip
    centres, paint = [], []
    for (lo, iris_lo, _), fs in zip(EYES, eye_faces, strict=True):
        c = sphere_centre(neutral[lo:iris_lo])
        centres.append(c)
        paint.append(eye_paint(neutral, fs, c))
    offsets = np.stack(
        [sum(read_obj(f) - neutral for f in ict_files(c, folder)) for c in kept]
    ).astype(np.float32)
    np.savez(
        out / "take.npz",
        neutral=neutral.astype(np.float32),
        faces=np.array(faces, np.int32),
        parts=np.array(parts, np.int32),
        eye_left=np.array(eye_faces[0], np.int32),
        eye_right=np.array(eye_faces[1], np.int32),
        offsets=offsets,
        weights=w[:, [names.index(c) for c in kept]].astype(np.float32),
        turn=turn.astype(np.float32),
        eye_centres=np.array(centres, np.float32),
        eye_paint_left=paint[0],
        eye_paint_right=paint[1],
        eye_colours=np.array(list(EYE_COLOURS.values()), np.float32),
        names=np.array(kept),
    )
    return [c for c in names if c not in kept]


def magnitudes(ict: Path, channels) -> dict[str, tuple[float, float]]:
    """Each channel's largest vertex offset in interocular distances, (ICT, facecast's CC0): how
    strong each face's shape is, in the face's own size (ICT: the eyeball centres; CC0: the
    eye joints). The CC0 shapes as facecast builds them, ``FACE_UNIT_GAINS`` applied (the
    README's table of these was measured before the gains)."""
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
    w = d["weights"]
    _keyed_shapes(ob, v, d["offsets"], d["names"], w)
    scene.frame_start, scene.frame_end = 1, len(w)
    _stage(scene, v, size, out)
    bpy.ops.render.render(animation=True)


def _keyed_shapes(ob, v: np.ndarray, offsets: np.ndarray, names, w: np.ndarray) -> None:
    """ICT's shapes on ``ob`` as shape keys, each keyed at every frame with its weight in ``w``
    (frames × shapes; a weight past 1 gets the slider's room)."""
    ob.shape_key_add(name="Basis")
    for k, name in enumerate(names):
        key = ob.shape_key_add(name=str(name))
        key.data.foreach_set("co", (v + offsets[k]).ravel())
        key.slider_max = max(1.0, float(w[:, k].max()))
        for f in range(len(w)):
            key.value = float(w[f, k])
            key.keyframe_insert("value", frame=f + 1)


def _stage(scene, v: np.ndarray, size: tuple[int, int], out: Path) -> None:
    """The camera on ICT's face area, filling the frame, and Workbench as the benchmarks use it."""
    import bpy  # noqa: TID251 (this half runs under the bpy wheel; the core never imports it)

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


def render_take(out: Path, size: tuple[int, int]) -> None:  # runs under the bpy wheel
    """The whole take on ICT's face: the shapes keyed per frame, the eyeballs as objects of
    their own turned about their centres."""
    import bpy  # noqa: TID251 (this half runs under the bpy wheel; the core never imports it)

    d = np.load(out / "take.npz")
    v = d["neutral"]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    paints = {"skin": (0.72, 0.55, 0.47, 1), "mouth": (0.09, 0.02, 0.02, 1),
              "tongue": (0.25, 0.08, 0.07, 1), "teeth": (0.78, 0.74, 0.64, 1)}  # fmt: skip
    mats = {}
    for name, rgba in paints.items():
        mats[name] = bpy.data.materials.new(name)
        mats[name].diffuse_color = rgba
    me = bpy.data.meshes.new("ict")
    me.from_pydata(v.tolist(), [], [[i for i in f if i >= 0] for f in d["faces"]])
    me.update()
    for _, _, name in PARTS:
        me.materials.append(mats[name])
    me.polygons.foreach_set("material_index", d["parts"])
    me.polygons.foreach_set("use_smooth", np.ones(len(me.polygons), bool))
    ob = bpy.data.objects.new("ict", me)
    scene.collection.objects.link(ob)
    w = d["weights"]
    _keyed_shapes(ob, v, d["offsets"], d["names"], w)
    eye_mats = []
    for k, rgb in enumerate(d["eye_colours"]):
        eye_mats.append(bpy.data.materials.new(f"eye{k}"))
        eye_mats[-1].diffuse_color = (*rgb.tolist(), 1.0)
    for e, side in enumerate(("left", "right")):
        lo, _, hi = EYES[e]
        c = d["eye_centres"][e]
        em = bpy.data.meshes.new(f"eye_{side}")
        em.from_pydata((v[lo:hi] - c).tolist(), [],
                       [[i - lo for i in f if i >= 0] for f in d[f"eye_{side}"]])  # fmt: skip
        em.update()
        for m in eye_mats:
            em.materials.append(m)
        em.polygons.foreach_set("material_index", d[f"eye_paint_{side}"])
        em.polygons.foreach_set("use_smooth", np.ones(len(em.polygons), bool))
        eye = bpy.data.objects.new(f"eye_{side}", em)
        eye.location = c.tolist()
        scene.collection.objects.link(eye)
        sign = 1.0 if e == 0 else -1.0  # the left eye (+x) looks outwards by turning about +y
        for f, (up, outwards) in enumerate(d["turn"][:, e]):
            eye.rotation_euler = (np.radians(-up), np.radians(sign * outwards), 0.0)
            eye.keyframe_insert("rotation_euler", frame=f + 1)
    scene.frame_start, scene.frame_end = 1, len(w)
    _stage(scene, v, size, out)
    bpy.ops.render.render(animation=True)


def track(out: Path, reference):
    """Encode the rendered frames and read them against the calibration take."""
    from facecast.evaluation.retrack import visibility
    from facecast.sources.mediapipe import read_video
    from facecast.video import encode_frames

    video = encode_frames(sorted((out / "frames").glob("frame_*.png")), FPS, out / "ict.mp4")
    return visibility(read_video(str(video)), reference)


def whole_take(ict: Path, which: str, keep: Path | None) -> None:
    """Render the demo or held-out take on ICT's face, re-track it and print what the judge
    benchmark prints for facecast's renders."""
    from facecast.demo.performance import held_out, six_emotions
    from facecast.evaluation.retrack import Label, compare
    from facecast.sources.mediapipe import read_video
    from facecast.video import encode_frames

    batch, segments = (six_emotions if which == "demo" else held_out)()
    labels = [Label(s.start, s.end, s.emotion) for s in segments]
    with tempfile.TemporaryDirectory() as tmp:
        out = keep or Path(tmp)
        (out / "frames").mkdir(parents=True, exist_ok=True)
        missing = prepare_take(ict, batch, out)
        subprocess.run([str(BLENDER), __file__, "--render-take", str(out), "320", "240"],
                       check=True, capture_output=True)  # fmt: skip
        frames = sorted((out / "frames").glob("frame_*.png"))
        video = encode_frames(frames, TAKE_FPS, out / "ict_take.mp4")
        r = compare(read_video(str(video)), batch, labels=labels)
        if keep:
            (out / "report.json").write_text(json.dumps(r.as_dict(), indent=1), "utf-8")
    missed = ", ".join(f"{k}→{v}" for k, v in r.emotions.items() if k != v) or "none"
    print(f"| {which} on the ICT FaceKit (direct) | {r.detected:.2f} | {r.mean_r:.3f} "
          f"({len(r.channels)}) | {r.gaze_r:.3f} | {r.gaze_r_open:.3f} | {r.recognised} "
          f"(missed: {missed}) | {r.jaccard:.3f} |")  # fmt: skip
    for seg in r.segments:
        cos = ", ".join(f"{k} {v:+.2f}" for k, v in seg["cosine"].items())
        print(f"  {seg['emotion']} -> {seg['recognised']}: {cos}")
    weak = sorted(k for k, c in r.channels.items() if c["r"] < 0.3)
    print(f"  channels read with r < 0.3: {', '.join(weak) or 'none'}")
    if missing:
        print(f"  no ICT shape for {', '.join(missing)}")


#: ``--travel``: how many landmarks make a shape's travel, the shortfall that earns a gain, the cap
TRAVEL_TOP, TRAVEL_SHORT, TRAVEL_CAP = 10, 1.15, 2.5


def landmark_travel(frames: list[Path]) -> np.ndarray:
    """Each frame's landmark travel from the first (a neutral face): the mean of the
    ``TRAVEL_TOP`` largest displacements of MediaPipe's 478 face landmarks, over the distance
    between the two iris centres (landmarks 468 and 473) at rest."""
    from PIL import Image

    from facecast.sources.mediapipe import _import, _quiet_native, find_model

    _, mp, vision, base_options = _import()
    options = vision.FaceLandmarkerOptions(
        base_options=base_options(model_asset_path=str(find_model())), num_faces=1
    )
    points = []
    with _quiet_native():
        landmarker = vision.FaceLandmarker.create_from_options(options)
        for f in frames:
            rgb = np.ascontiguousarray(np.asarray(Image.open(f).convert("RGB")))
            found = landmarker.detect(mp.Image(image_format=mp.ImageFormat.SRGB, data=rgb))
            if not found.face_landmarks:
                raise SystemExit(f"{f}: no face found")
            h, w = rgb.shape[:2]
            points.append([[p.x * w, p.y * h] for p in found.face_landmarks[0]])
        landmarker.close()
    p = np.array(points)
    ipd = np.linalg.norm(p[0, 468] - p[0, 473])
    moved = np.sort(np.linalg.norm(p - p[0], axis=2), axis=1)[:, -TRAVEL_TOP:]
    return moved.mean(axis=1) / ipd


def travel(ict: Path, keep: Path | None) -> None:
    """Each calibration channel at 1 on both faces: the landmark travel, the ratio, the gain."""
    from facecast.channels import get_schema
    from facecast.character.assets import FACE_UNIT_GAINS, pack_assets
    from facecast.demo.performance import calibration
    from facecast.frames import FrameBatch
    from facecast.pipeline import bake_take
    from facecast.takes import Take

    schema = get_schema("arkit52")
    channels = [p.channel for p in calibration()[1]]
    w = np.zeros((len(channels) + 1, len(schema)))
    for i, c in enumerate(channels):
        w[i + 1, schema.index[c]] = 1.0
    batch = FrameBatch(time=np.arange(len(w)) / TAKE_FPS, weights=w, schema=schema,
                       source={"format": "facecast-demo", "fps": TAKE_FPS})  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        out = keep or Path(tmp)
        (out / "frames").mkdir(parents=True, exist_ok=True)
        prepare_take(ict, batch, out)
        subprocess.run([str(BLENDER), __file__, "--render-take", str(out), "640", "480"],
                       check=True, capture_output=True)  # fmt: skip
        ict_travel = landmark_travel(sorted((out / "frames").glob("frame_*.png")))
        # the CC0 data as it is: the gains divided out
        packed = pack_assets(out / "cc0.npz", gains=False)
        take = out / "travel.fctake"
        Take.from_frames(batch).save(take)
        bake_take(take, TAKE_FPS)
        env = {**os.environ, "FACECAST_BLENDER_PYTHON": str(BLENDER),
               "FACECAST_ASSETS": str(packed)}  # fmt: skip
        cmd = [sys.executable, "-m", "facecast", "render", str(take), "--direct", "-o",
               str(out / "cc0"), "--size", "640x480", "-q"]  # fmt: skip
        subprocess.run(cmd, check=True, env=env)
        cc0_travel = landmark_travel(sorted((out / "cc0").glob("frame_*.png")))
    ratio = dict(zip(channels, ict_travel[1:] / np.maximum(cc0_travel[1:], 1e-9), strict=True))
    gains = gains_by_rule(ratio)
    print("| channel | landmark travel, interocular distances: CC0 | ICT | ICT / CC0 | gain by the "
          "rule | FACE_UNIT_GAINS |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for i, c in enumerate(channels):
        print(f"| {c} | {cc0_travel[i + 1]:.3f} | {ict_travel[i + 1]:.3f} | {ratio[c]:.2f} | "
              f"{gains[c]:.2f} | {FACE_UNIT_GAINS.get(c, 1.0):.2f} |")  # fmt: skip


def gains_by_rule(ratio: dict[str, float]) -> dict[str, float]:
    """Each channel's gain from its travel ratio (ICT / CC0): a pair's two sides by their mean;
    1 unless that falls short of ICT by more than ``TRAVEL_SHORT``; at most ``TRAVEL_CAP``."""
    out = {}
    for c, r in ratio.items():
        pair = [c.replace(a, b) for a, b in (("Left", "Right"), ("Right", "Left")) if a in c]
        mean = float(np.mean([r] + [ratio[p] for p in pair if p in ratio]))
        out[c] = round(min(mean, TRAVEL_CAP), 2) if mean > TRAVEL_SHORT else 1.0
    return out


def main() -> None:
    for flag, half in (("--render", render), ("--render-take", render_take)):
        if flag in sys.argv:  # the Blender half
            i = sys.argv.index(flag)
            half(Path(sys.argv[i + 1]), (int(sys.argv[i + 2]), int(sys.argv[i + 3])))
            return
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ict", type=Path, help="a checkout of github.com/ICT-VGL/ICT-FaceKit")
    ap.add_argument("--channels", default=None, help="ARKit channels (default: calibrate's 43)")
    ap.add_argument("--compare", action="store_true", help="facecast's own character beside it")
    ap.add_argument("--keep", type=Path, default=None, help="keep the frames and video here")
    ap.add_argument("--take", choices=("demo", "held-out"), default=None,
                    help="play the judge benchmark's take instead and re-track it")  # fmt: skip
    ap.add_argument("--travel", action="store_true",
                    help="each shape's landmark travel on both faces")  # fmt: skip
    args = ap.parse_args()
    if not (args.ict / "FaceXModel" / "generic_neutral_mesh.obj").is_file():
        raise SystemExit(f"{args.ict}: not an ICT FaceKit checkout (no FaceXModel/)")
    if args.take:
        whole_take(args.ict, args.take, args.keep)
        return
    if args.travel:
        travel(args.ict, args.keep)
        return
    from facecast.demo.performance import calibration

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
