"""Run under the bpy wheel: draw every facecast panel into a recording layout (the wheel has no
window to draw into), then measure each text it shows with Blender's own UI font (``blf``, 11 px
at UI scale 1) against the width the layout gives it in the default sidebar. Also: every button
and field shown has a tooltip.

Input JSON: {"width": pixels of the sidebar's content}. Output JSON: {"checked": [...],
"problems": [...], "untipped": [...]}.
"""

import importlib
import json
import sys

import bpy
import facecast_blender
from facecast_blender import ui

blf = importlib.import_module("blf")  # Blender's, importable once bpy is
data = json.load(sys.stdin)
blf.size(0, 11)
ICON, PAD = 20, 10  # an icon's width, and a widget's inner margins (px)


def text_width(text: str) -> float:
    return blf.dimensions(0, text)[0]


class Layout:
    """Records what a panel's draw() puts where (the parts of bpy.types.UILayout it uses)."""

    def __init__(self, kind="col", factor=None):
        self.kind, self.factor, self.items = kind, factor, []
        self.active = self.enabled = True

    def _child(self, kind, factor=None):
        child = Layout(kind, factor)
        self.items.append(child)
        return child

    def column(self, **_):
        return self._child("col")

    def row(self, **_):
        return self._child("row")

    def box(self):
        return self._child("box")

    def split(self, factor=0.5, **_):
        return self._child("split", factor)

    def label(self, text="", icon="NONE", **_):
        self.items.append(("label", text, icon != "NONE"))

    def operator(self, idname, text=None, icon="NONE", **_):
        op = getattr(getattr(bpy.ops, idname.split(".")[0]), idname.split(".")[1])
        rna = op.get_rna_type()
        self.items.append(("op", rna.name if text is None else text, icon != "NONE",
                           rna.description, idname))  # fmt: skip
        return type("Props", (), {})()

    def prop(self, owner, name, text=None, **_):
        p = owner.bl_rna.properties[name]
        self.items.append(("prop", p.name if text is None else text, p.type, p.description, name))

    def separator(self, **_):
        pass

    def template_list(self, *_, **__):
        pass


checked, problems, untipped = [], [], []


def measure(node, width: float, where: str) -> None:
    if isinstance(node, Layout):
        inner = width - 12 if node.kind == "box" else width
        n = len(node.items) or 1
        for i, item in enumerate(node.items):
            if node.kind == "row":
                w = inner / n
            elif node.kind == "split":
                w = inner * node.factor if i == 0 else inner * (1 - node.factor) / max(n - 1, 1)
            else:
                w = inner
            measure(item, w, where)
        return
    kind, text, *rest = node
    if kind == "label":
        need = text_width(text) + (ICON if rest[0] else 0) + PAD
    elif kind == "op":
        has_icon, tip, idname = rest
        need = (text_width(text) + (ICON if has_icon else 0) + PAD) if text else ICON
        if not tip:
            untipped.append(idname)
    else:  # a property
        ptype, tip, name = rest
        if not tip:
            untipped.append(name)
        if not text:
            need = 0
        elif ptype == "BOOLEAN":  # a checkbox and its text
            need = ICON + text_width(text) + PAD
        elif ptype in ("INT", "FLOAT"):  # "Name: value" inside the field
            need = text_width(f"{text}: 00000") + 2 * PAD
        else:  # a field with its own label: drawn through ui.field instead
            problems.append(f"{where}: {name} has its label inside a field ({text!r})")
            return
    checked.append({"where": where, "text": text, "need": round(need), "width": round(width)})
    if need > width:
        problems.append(f"{where}: {text!r} needs {need:.0f} px of {width:.0f}")


facecast_blender.register()
# the Render panel's status line and the judge's summary at their longest (a 5-minute take)
settings = bpy.context.scene.facecast
settings.job_status = "Judged 9000/9000, 12:00 left"
settings.judge_report = json.dumps({
    "detected": 1.0, "mean_r": 0.699, "mean_r_seen": 0.826, "unseen": ["a"] * 8,
    "channels": {str(i): {} for i in range(36)}, "gaze_r": 0.805, "labelled": 6, "recognised": 4,
    "emotions": {"happiness": "happiness", "disgust#2": "anger", "fear#2": "surprise"},
})  # fmt: skip
try:
    for cls in ui.CLASSES:
        if not issubclass(cls, bpy.types.Panel):
            continue
        panel = type("P", (), {"layout": Layout()})()
        cls.draw(panel, bpy.context)
        measure(panel.layout, data["width"], cls.bl_label)
finally:
    facecast_blender.unregister()
print(json.dumps({"checked": checked, "problems": problems, "untipped": untipped}))
