"""The extension's life cycle and its operators, under the real bpy wheels (4.2, 4.5 and 5.0)."""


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


def test_the_extension_zip_installs_and_brings_its_own_core(blender, tmp_path):
    """What a user does: install dist/facecast_blender-<version>-linux-x64.zip (``make addon``)
    into a clean Blender user folder; it enables, runs on its bundled wheels and packed face
    data."""
    import tomllib

    from tests.conftest import ROOT

    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    zip_path = ROOT / "dist" / f"facecast_blender-{version}-linux-x64.zip"
    if not zip_path.exists():
        import pytest

        pytest.skip("the extension zip is not built (make addon)")
    video = tmp_path / "out.mp4"
    out = blender(
        "blender_install.py",
        # what the zip leaves out is made unimportable, as in a user's Blender
        {"zip": str(zip_path), "video": str(video),
         "absent": ["scipy", "imageio_ffmpeg", "typer", "rich", "numba", "mediapipe"]},
        env={"BLENDER_USER_RESOURCES": str(tmp_path / "user")},
    )  # fmt: skip
    assert out["installed"] == ["FINISHED"] and out["enabled"]
    assert {"build_character", "live_start", "render"} <= set(out["operators"])
    assert out["shape_keys"] == 40 and out["assets"] == "packed"
    assert out["core_from"].startswith(str(tmp_path / "user"))  # the bundled wheel, not ours
    assert out["after_disable"] is False
    # rendered by Blender's FFmpeg (no ffmpeg binary in the zip), no left-out module loaded
    assert out["render"] == ["FINISHED"] and video.read_bytes()[4:8] == b"ftyp"
    assert out["absent_loaded"] == []


def test_one_default_mapping_in_the_core_the_cli_and_the_extension(blender):
    """Issue 12: the extension's Mapping field, every CLI --mapping and the core's Retargeter
    start from the same mapping."""
    import inspect

    from facecast.cli import authoring, mapping, retarget
    from facecast.pipeline import bake_take
    from facecast.retarget import DEFAULT_MAPPING, Retargeter
    from tests.blender.conftest import run_code

    code = (
        "import bpy, json, facecast_blender; facecast_blender.register()\n"
        "mapping = bpy.context.scene.facecast.mapping; facecast_blender.unregister()\n"
        "print(json.dumps({'mapping': mapping}))"
    )
    assert run_code(blender.python, code)["mapping"] == DEFAULT_MAPPING
    assert Retargeter().mapping.id == DEFAULT_MAPPING == "paper-fit"
    assert inspect.signature(bake_take).parameters["mapping"].default == DEFAULT_MAPPING
    for fn in (retarget.retarget, authoring.bake, mapping.show, mapping.evaluate):
        option = next(p.default for n, p in inspect.signature(fn).parameters.items()
                      if n == "mapping")  # fmt: skip
        assert getattr(option, "default", option) == DEFAULT_MAPPING, fn.__name__
