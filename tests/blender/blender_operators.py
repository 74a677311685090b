"""Run under the bpy wheel: the animator's path through the extension's operators, headless.

Build the character; go live on a loopback port while the six-emotion performance streams as Live
Link Face; preview; record; stop (bake + load); simplify; store in the Gesticon, search, insert;
store a calibration row; punch in a range; render a few frames to MP4. The UI timer is driven by
hand (there is no event loop in the bpy module).

Input JSON: {"dir": path}. Output JSON: what each step left behind.
"""

import json
import sys
import threading
import time
from pathlib import Path

import bpy
import imageio_ffmpeg
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "blender"))
import facecast_blender
from facecast_blender import bridge, runtime

from facecast.anim.edit import combined_curves
from facecast.demo.performance import six_emotions
from facecast.sources.transport import send_frames
from facecast.takes import load_take

data = json.load(sys.stdin)
folder = Path(data["dir"])
bpy.ops.wm.read_factory_settings(use_empty=True)
facecast_blender.register()
scene = bpy.context.scene
s = scene.facecast
out = {}
T0 = time.time()


def mark(what):
    print(f"[{time.time() - T0:7.2f}s] {what}", file=sys.stderr, flush=True)


mark("build_character")
assert bpy.ops.facecast.build_character() == {"FINISHED"}
r = bpy.context.scene.render
out["built_size"] = [r.resolution_x, r.resolution_y, r.resolution_percentage]
board = s.board
out["built"] = {"board": board.name, "shape_keys": len(s.body.data.shape_keys.key_blocks)}

s.port = 0
s.mapping = "paper"
mark("live_start")
assert bpy.ops.facecast.live_start() == {"FINISHED"}
port = runtime.session().receiver.port
batch, _ = six_emotions()


def _recording_label():
    """The Record panel's text, as the sidebar draws it."""
    from facecast_blender import ui

    return ui.recording_text(s, runtime.session(), bpy.context.scene.render.fps)


def stream(frames, speed=6.0):
    t = threading.Thread(
        target=send_frames, args=(frames, "livelinkface", port), kwargs={"speed": speed}
    )
    t.start()
    return t


def pump(thread=None, seconds=0.0, watch=None):
    """Run the UI timer until the sender is done (and a bit more); with ``watch``, note what the
    panel shows every 0.25 s meanwhile: the frames recorded and the board's pose (the preview)."""
    end = time.time() + seconds
    seen = time.time()
    while (thread is not None and thread.is_alive()) or time.time() < end:
        runtime._tick()
        if watch is not None and time.time() - seen >= 0.25:
            seen = time.time()
            pose = [round(v, 6) for pb in board.pose.bones for v in pb.location]
            watch.append({"recorded": s.recorded, "status": s.status, "pose": pose,
                          "label": _recording_label()})  # fmt: skip
        time.sleep(0.01)
    for _ in range(5):
        runtime._tick()
        time.sleep(0.01)


sender = stream(batch.select(slice(0, 120)))
pump(sender)
out["preview"] = {
    "status": s.status,
    "rate": s.rate,
    "moved": max(abs(v) for pb in board.pose.bones for v in pb.location),
}
mark("record_start")
assert bpy.ops.facecast.record_start() == {"FINISHED"}
sender = stream(batch)
out["during_recording"] = []
pump(sender, 0.2, out["during_recording"])
out["recorded_frames"] = s.recorded
mark("record_stop")
assert bpy.ops.facecast.record_stop() == {"FINISHED"}, "record_stop"
take_path = Path(s.take_path)
take = load_take(take_path)
adt = board.animation_data
capture = adt.nla_tracks["facecast capture"].strips[0].action
out["take"] = {
    "frames": len(take.frames),
    "has_curves": take.curves is not None,
    "capture_fcurves": sum(1 for _ in bridge.fcurves_for_action(board, capture)),
    "capture_keys": sum(
        len(fc.keyframe_points) for fc in bridge.fcurves_for_action(board, capture)
    ),
    "edit_action": adt.action.name,
    "blend_type": adt.action_blend_type,
    "frame_end": scene.frame_end,
}
mark("simplify")
# called from Python with no argument, as from the panel: the scene's Max error holds
from facecast.anim.ops import simplified  # noqa: E402

s.max_error = 0.005
expect = {e: simplified(load_take(take_path), e, s.align).keys_after for e in (0.002, 0.005)}
assert bpy.ops.facecast.simplify() == {"FINISHED"}
capture = adt.nla_tracks["facecast capture"].strips[0].action
out["simplified_keys"] = sum(
    len(fc.keyframe_points) for fc in bridge.fcurves_for_action(board, capture)
)
out["simplify_scene_setting"] = {"keys": load_take(take_path).curves.keys, "expect": expect}

s.db_path = str(folder / "gesticon.sqlite")
s.clip_name, s.clip_emotion, s.clip_tags = "six emotions", "mixed", "demo, test"
mark("gesticon_save")
assert bpy.ops.facecast.gesticon_save() == {"FINISHED"}
s.search_text = "six"
mark("gesticon_search")
assert bpy.ops.facecast.gesticon_search() == {"FINISHED"}
out["clips"] = [c.name for c in s.clips]
scene.frame_set(30)
keys_before_insert = load_take(take_path).curves.keys
mark("gesticon_insert")
assert bpy.ops.facecast.gesticon_insert(blend=4) == {"FINISHED"}
out["insert"] = {"before": keys_before_insert, "after": load_take(take_path).curves.keys}

scene.frame_set(0)
board.pose.bones["PJaw"].location[2] = 0.2
s.source_shape = "JawOpen"
mark("store_row")
assert bpy.ops.facecast.store_row() == {"FINISHED"}
mapping = json.loads(Path(s.mapping).read_text())
out["row"] = [e for e in mapping["entries"] if e["source"] == "JawOpen"]
board.pose.bones["PJaw"].location[2] = 0.0
s.mapping = "paper"

s.use_range, s.punch_start, s.punch_end, s.region, s.blend = True, 40, 80, "mouth", 4
before = load_take(take_path)
mark("record_start")
assert bpy.ops.facecast.record_start() == {"FINISHED"}
sender = stream(batch.select(slice(0, 200)))
pump(sender, 0.2)
mark("record_stop")
assert bpy.ops.facecast.record_stop() == {"FINISHED"}
after = load_take(take_path)
probe = np.arange(0, 120, dtype=float)
mouth = "PMouth_L.x"
was = combined_curves(before)[mouth].evaluate(probe)
now = combined_curves(after)[mouth].evaluate(probe)
brow = "PBrows.z"
out["punch_in"] = {
    "same_path": Path(s.take_path) == take_path,
    "changed_frames": probe[np.abs(now - was) > 1e-6].tolist(),
    "brows_unchanged": bool(
        np.allclose(combined_curves(before)[brow].evaluate(probe),
                    combined_curves(after)[brow].evaluate(probe), atol=1e-6)
    ),
}  # fmt: skip
mark("live_stop")
assert bpy.ops.facecast.live_stop() == {"FINISHED"}

mark("resolve keeps the edit layers")
from facecast.anim import edit  # noqa: E402

edited = edit.insert_key(load_take(take_path), "PJaw.z", 50, 0.2, falloff=6)
edited = edit.insert_key(edit.add_layer(edited, "brows"), "PBrows.z", 60, -0.1, layer="brows")
edit.History(take_path).apply(edited)
s.mapping = "auto"
assert bpy.ops.facecast.resolve() == {"FINISHED"}
resolved = load_take(take_path)
tracks = {t.name: t for t in adt.nla_tracks}
brows_track = tracks.get("facecast layer brows")
scene.frame_set(50)
out["resolve"] = {
    "mapping": resolved.curves.meta["mapping"],
    "layers_same": edit.layers(resolved) == edit.layers(edited),
    "tracks": sorted(tracks),
    "brows_keys": sum(
        len(fc.keyframe_points)
        for fc in bridge.fcurves_for_action(board, brows_track.strips[0].action)
    )
    if brows_track
    else 0,
    "edit_paths": sorted(fc.data_path for fc in bridge.fcurves_for_action(board, adt.action)),
    "jaw_at_50": board.pose.bones["PJaw"].location[2],
    "core_jaw_at_50": float(combined_curves(resolved)["PJaw.z"].evaluate(np.array([50.0]))[0]),
}
edit.History(take_path).undo()
out["resolve"]["undone_mapping"] = load_take(take_path).curves.meta["mapping"]
s.mapping = "paper"

mark("allow list and a failing receiver")
s.allow = "127.0.0.2"  # the sender below is 127.0.0.1: refused and counted
assert bpy.ops.facecast.live_start() == {"FINISHED"}
port = runtime.session().receiver.port
pump(stream(batch.select(slice(0, 20)), speed=20.0))
out["allow"] = {"errors": s.errors, "recorded": s.recorded, "status": s.status}
runtime.session().receiver._sock.close()  # not a packet's fault: the socket goes away
for _ in range(50):
    if runtime.session() is None:
        break
    runtime._tick()
    time.sleep(0.02)
out["failed"] = {"status": s.status, "session_gone": runtime.session() is None}
s.allow = ""

scene.frame_start, scene.frame_end = 0, 2
s.render_path = str(folder / "clip.mp4")
scene.render.resolution_x, scene.render.resolution_y = 192, 144  # Output Properties, at 50 %
scene.render.resolution_percentage = 50
mark("render")
assert bpy.ops.facecast.render() == {"FINISHED"}
reader = imageio_ffmpeg.read_frames(str(folder / "clip.mp4"))
out["render"] = {"size": (folder / "clip.mp4").stat().st_size, "pixels": next(reader)["size"],
                 "frames": sum(1 for _ in reader)}  # fmt: skip
facecast_blender.unregister()
print(json.dumps(out))
