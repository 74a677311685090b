"""The extension's life cycle and its operators, under the real bpy wheels (4.5 and 5.0)."""


def test_register_unregister_twice_leaves_nothing_behind(blender):
    out = blender("blender_register.py", {})
    before = out["before"]
    for r in out["rounds"]:
        reg, live, after = r["registered"], r["live"], r["after"]
        assert reg["scene_prop"] and "FACECAST_PT_live" in reg["types"]
        assert {"build_character", "live_start", "record_stop", "simplify"} <= set(reg["operators"])
        assert live["timers"] and live["runtime"]  # Start made one runtime object and its timer
        assert after["types"] == before["types"] == []
        assert not after["scene_prop"] and not after["timers"] and after["runtime"] == []
        assert after["load_pre"] == before["load_pre"]
