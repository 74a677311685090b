"""Issue 15: the panels' labels fit the default sidebar width (short labels, full tooltips),
measured with Blender's own UI font under every Blender version."""

#: the content width of the 3D viewport's sidebar at its default size and UI scale 1, in pixels,
#: read off the GUI Blender's screenshot of it (docs/panel.png: 190 px between the margins)
SIDEBAR = 190


def test_every_label_fits_the_default_sidebar_and_has_a_tooltip(blender):
    out = blender("blender_panels.py", {"width": SIDEBAR})
    assert len(out["checked"]) >= 30  # every button, label and field text of the seven panels
    texts = {c["text"] for c in out["checked"]}  # with the Render panel's status and summary
    shown = {"Judged 9000/9000, 12:00 left", "disgust#2 as anger", "Seen r 0.83 (28 ch)"}
    assert shown <= texts
    assert out["problems"] == []
    assert out["untipped"] == []
    # the measure is real: the long names of before would not fit beside another button
    long = blender("blender_panels.py", {"width": SIDEBAR * 0.6})
    assert any("needs" in p for p in long["problems"])


def test_the_buttons_side_by_side_have_short_labels(blender):
    out = blender("blender_panels.py", {"width": SIDEBAR})
    texts = {c["text"] for c in out["checked"]}
    assert {"Build", "Attach", "Record", "Stop", "Store Row", "Solve"} <= texts
