"""Run by a GUI Blender under Xvfb (``test_gui_jobs.py``): Render Video and Judge Video
clicked in the panel (invoked, as a click does) and polled from timers while they run, then
each run again and stopped with Esc (printing PRESS ESC, at which the test presses the key
through the X server). Writes what it saw as JSON.

Arguments after ``--``: site-packages with numpy + the core + the extension (.pth), the take,
the video to render, the video whose render is stopped, the Judge Python, the JSON to write."""

import json
import re
import site
import sys
import traceback

import bpy

ARGS = sys.argv[sys.argv.index("--") + 1 :]
site.addsitedir(ARGS[0])  # numpy, the core, the extension (.pth)
TAKE, VIDEO, STOPPED, PYTHON, OUT = ARGS[1:6]

import facecast_blender  # noqa: E402
from facecast_blender import ops  # noqa: E402

bpy.context.preferences.view.show_splash = False
bpy.context.preferences.view.render_display_type = "NONE"  # keep the interface, as one may
facecast_blender.register()
seen = {"render": [], "judge": [], "stopped_render": [], "stopped_judge": []}


def main_area() -> dict:
    win = bpy.context.window_manager.windows[0]
    area = max((a for a in win.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width)
    return {"window": win, "screen": win.screen, "area": area}


def click(op: str) -> list[str] | str:
    """The operator invoked in the 3D view, as a click in its panel does: its result, or the
    error it reported."""
    with bpy.context.temp_override(**main_area()):
        try:
            return sorted(getattr(bpy.ops.facecast, op)("INVOKE_DEFAULT"))
        except RuntimeError as e:  # an operator's error report, raised for a script
            return str(e)


def settings():
    return bpy.context.scene.facecast


def step(key: str, then, until=None):
    """A timer: record the panel's status under ``key`` while the job runs (and press Esc once
    ``until(status)`` holds), then call ``then``."""

    def tick():
        s = settings()
        seen[key].append([s.job_status, ops.running_job()])
        pressed = seen.setdefault(key + "_esc", [])
        if until is not None and until(s.job_status) and not pressed:
            pressed.append(s.job_status)
            print("PRESS ESC", flush=True)  # the test presses it, through the X server
        if ops.running_job():
            return 0.1
        bpy.app.timers.register(then, first_interval=0.2)
        return None

    bpy.app.timers.register(tick, first_interval=0.05)


def _frame(status: str) -> int:
    """The frames done in a status line ("Frame 3/40, 0:31 left"), else -1."""
    m = re.match(r"Frame (\d+)/", status)
    return int(m[1]) if m else -1


#: The clicks in order: the key the panel's statuses are kept under, the operator, the video it
#: renders or judges, and when Esc is pressed (None: never).
STEPS = [
    ("render", "render", VIDEO, None),
    ("judge", "judge", VIDEO, None),
    ("stopped_render", "render", STOPPED, lambda st: _frame(st) >= 2),
    ("stopped_judge", "judge", VIDEO, lambda st: st.startswith("Judging")),
]


def setup():
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    bpy.ops.facecast.build_character()
    ops.load_take_on_board(bpy.context, TAKE)
    settings().judge_python = PYTHON
    seen["frames"] = bpy.context.scene.frame_end - bpy.context.scene.frame_start + 1
    run(0)


def run(i: int) -> None:
    """Click step ``i`` (after keeping what step ``i - 1`` left: the status line and the judge's
    report); after the last, write what was seen and quit."""
    s = settings()
    if i > 0:
        key = STEPS[i - 1][0]
        seen[key + "_status"] = s.job_status
        seen[key + "_report"] = json.loads(s.judge_report) if s.judge_report else None
    try:
        if i < len(STEPS):
            key, op, video, until = STEPS[i]
            s.render_path = video
            seen[key + "_click"] = click(op)
            if i == 0:
                seen["judge_while_rendering"] = click("judge")  # one job at a time
            step(key, lambda: run(i + 1), until)
            return
    except Exception:  # said in the JSON; Blender quits rather than wait for the test's timeout
        seen["error"] = traceback.format_exc()
    with open(OUT, "w") as fh:
        json.dump(seen, fh)
    bpy.ops.wm.quit_blender()


bpy.app.timers.register(setup, first_interval=0.5)
