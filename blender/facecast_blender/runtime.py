"""The one live runtime: a core :class:`facecast.live.LiveSession` and the timer that
polls it. Created by Start, torn down by Stop, by ``unregister()`` and before a file loads."""

from __future__ import annotations

import bpy

from . import animate

_state: dict = {}  # the single runtime object lives here while live: {"session": ..., "scene": ...}

INTERVAL = 1 / 60


def session():
    return _state.get("session")


def start(scene, session_obj) -> None:
    stop()
    _state.update(session=session_obj, scene_name=scene.name)
    bpy.app.timers.register(_tick, first_interval=INTERVAL)


def stop() -> None:
    s = _state.pop("session", None)
    _state.clear()
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)
    if s is not None:
        s.stop()


def _tick():
    s = _state.get("session")
    scene = bpy.data.scenes.get(_state.get("scene_name", ""))
    if s is None or scene is None:
        return None  # ends the timer
    settings = scene.facecast
    try:
        pose = s.poll()
    except Exception as e:  # shown in the panel; the stream goes on
        settings.status = f"error: {e}"
        return INTERVAL
    stats = pose.stats
    if stats.get("failed"):  # the receiver stopped by itself: say why, keep what was recorded
        settings.status = f"failed: {stats['failed']}"
        stop()
        return None
    settings.status = "recording" if s.recording else "live"
    settings.rate = float(stats.get("rate", 0.0) or 0.0)
    settings.errors = int(stats.get("decode_errors", 0) or 0) + int(stats.get("rejected", 0) or 0)
    settings.tracked = pose.tracked
    settings.recorded = s.recorded
    if pose.latency_ms is not None:
        settings.latency_ms = pose.latency_ms
    board = settings.board
    if pose.values is not None and settings.preview and board is not None:
        animate.apply_pose(board, dict(zip(pose.channels, pose.values.tolist(), strict=True)))
    _state["ticks"] = _state.get("ticks", 0) + 1
    if _state["ticks"] % REDRAW_EVERY == 0:
        redraw()
    return INTERVAL


#: the sidebar's status and the recording counter are redrawn every this many ticks (~10 Hz):
#: Blender redraws a panel by itself only when the mouse moves over it
REDRAW_EVERY = 6


def redraw() -> None:
    """Redraw the sidebar (and the timeline) of every 3D view: Blender redraws a panel by
    itself only under the mouse."""
    for window in bpy.context.window_manager.windows:  # none when headless
        for area in window.screen.areas:
            if area.type in {"VIEW_3D", "DOPESHEET_EDITOR"}:
                area.tag_redraw()


@bpy.app.handlers.persistent
def _on_load_pre(*_args) -> None:
    stop()


def register() -> None:
    bpy.app.handlers.load_pre.append(_on_load_pre)


def unregister() -> None:
    stop()
    if _on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_on_load_pre)
