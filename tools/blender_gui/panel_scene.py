"""Run by a GUI Blender under Xvfb (``tools/panel_screenshot.py``): register the extension, build
the character, load a take, open the sidebar; print READY, then (after the facecast tab has been
clicked from outside with xdotool) take a screenshot and quit.

Arguments after ``--``: site-packages with numpy + the core + the extension (.pth), the PNG to
write, the take, and the seconds to wait before the screenshot."""

import site
import sys
import threading

import bpy

site.addsitedir(sys.argv[sys.argv.index("--") + 1])  # numpy, the core, the extension (.pth)
import facecast_blender

ARGS = sys.argv[sys.argv.index("--") + 1 :]
OUT, TAKE, WAIT = ARGS[1], ARGS[2], float(ARGS[3])
bpy.context.preferences.view.show_splash = False
facecast_blender.register()


def setup():
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    bpy.ops.facecast.build_character()
    from facecast_blender.ops import load_take_on_board

    load_take_on_board(bpy.context, TAKE)
    s = bpy.context.scene.facecast
    s.port = 0  # go live for real: the demo performance streams as Live Link Face on loopback
    bpy.ops.facecast.live_start()
    from facecast_blender import runtime

    from facecast.demo.performance import six_emotions
    from facecast.sources.transport import send_frames

    port = runtime.session().receiver.port
    batch, _ = six_emotions()
    threading.Thread(target=send_frames, args=(batch, "livelinkface", port), daemon=True).start()
    win = bpy.context.window_manager.windows[0]
    area = max(
        (a for a in win.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height
    )
    area.spaces.active.show_region_ui = True  # the sidebar; its facecast tab is clicked outside
    print("READY", flush=True)
    return None


def shoot():
    win = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=win, screen=win.screen):
        bpy.ops.screen.screenshot(filepath=OUT)
    bpy.ops.facecast.live_stop()
    bpy.ops.wm.quit_blender()
    return None


bpy.app.timers.register(setup, first_interval=0.5)
bpy.app.timers.register(shoot, first_interval=WAIT)
