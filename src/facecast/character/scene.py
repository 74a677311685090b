"""What a 3D front end builds for a character with its face board, as plain arrays (no ``bpy``).

:func:`character_scene` turns the CC0 MakeHuman assets and a rig file into a
:class:`CharacterScene`: the body mesh (helper geometry masked), the two eyeballs, the driven face
shapes as per-vertex offsets, the face-board armature (one bone per control, with its travel
limits, plus the rig's jaw, neck and eye bones), the drivers (shape weight = Σ clamp(k · value, lo,
hi), clamped to [0, 1] by the shape-key slider) and, for every rig channel, the property it
animates. The Blender extension (``blender/facecast_blender/character.py``) only instantiates it;
the glTF export uses the same mesh.

Conventions (Blender frame, metres, Z up, the character looks along −Y):

- panel bones point along −Y with roll π, so their local +x is the character's left (world +X)
  and local +z is *down* (world −Z), the MHX panel convention; only the rig's axes are free, the
  others are locked by the Limit Location constraint;
- the neck, jaw and eye bones rest with the identity orientation (pointing along +Y), so their
  pose rotations are rotations in the Blender frame about the bone's head (the joint), which is
  what the core's face model applies (`FaceModel.rotate_head`, `FaceModel.eyes`);
- channels in degrees are stored in Blender in radians (``scale``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from facecast.character.look import (
    eye_radius,
    eyeball,
    mouth_light_position,
    mpfb_materials,
    skin_colours,
    teeth_colours,
)
from facecast.character.model import FaceModel
from facecast.character.teeth import build_teeth, follow
from facecast.rig.model import ControlRig

__all__ = [
    "GAZE_BONE",
    "GAZE_DISTANCE",
    "BoardScene",
    "BoneSpec",
    "ChannelTarget",
    "CharacterScene",
    "ShapeDriver",
    "board_scene",
    "channel_targets",
    "character_scene",
    "gaze_direction",
    "gaze_target",
]

#: The hm08 helper parts that are shown with the body; the helper teeth are not (one smooth band
#: per jaw): crowns built inside them are (:mod:`facecast.character.teeth`).
SHOWN_PARTS = ("lashes", "tongue")
#: Where the helper tongue is moved (m, +Y back, +Z up): the CC0 proxy's back rises level with
#: the lower teeth's edge, so it filled an open mouth; lowered 1 cm and set 3 mm back it lies on
#: the floor of the mouth behind the lower teeth, and the jaw shapes still move it.
TONGUE_OFFSET = (0.0, 0.003, -0.010)

#: The gaze-target mode (as in the MHX rig): a ``Gaze`` bone this far (m) in front of the eyes,
#: a child of the neck; both eyes aim at it (Damped Track) and the take moves it. The paper's
#: add-on places its target 6 units in front of the eye (``GAZE_DISTANCE = 6``,
#: mhx-face-panel §9.6), in MakeHuman 1.0's decimetre units: 0.6 m.
GAZE_BONE = "Gaze"
GAZE_DISTANCE = 0.6

#: Where the face board stands, relative to the head pivot (metres), and its size.
BOARD_OFFSET = (0.22, -0.05, 0.05)
BOARD_SIZE = 0.2
BOARD_BONE = 0.012


@dataclass(frozen=True)
class BoneSpec:
    """One armature bone: rest head and tail (metres), roll (radians), parent, and for panel
    controls the free axes with their limits ``{"x": (lo, hi), ...}``."""

    name: str
    head: tuple[float, float, float]
    tail: tuple[float, float, float]
    roll: float = 0.0
    parent: str | None = None
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    rotation_mode: str = "XYZ"
    deform: bool = False


@dataclass(frozen=True)
class ShapeDriver:
    """The driver of one shape key: ``value = Σ clamp(k · channel, lo, hi)`` over its terms."""

    shape: str
    terms: tuple[tuple[str, float, float, float], ...]  # (rig channel, k, lo, hi)

    def expression(self, names: dict[str, str]) -> str:
        """A Blender *simple expression* (no Python needed) over variables named in ``names``."""
        parts = []
        for channel, k, lo, hi in self.terms:
            parts.append(f"min(max({k!r}*{names[channel]},{lo!r}),{hi!r})")
        return "+".join(parts) if parts else "0.0"


@dataclass(frozen=True)
class ChannelTarget:
    """Where a rig channel lives in the scene: a pose bone's ``location``, ``rotation_euler`` or
    ``rotation_quaternion`` component, or a custom property of the armature object; the value in
    the scene is ``scale`` × the rig value."""

    channel: str
    kind: str  # "bone" or "property"
    bone: str | None
    data_path: str  # relative to the armature object
    index: int
    scale: float = 1.0
    transform: str | None = None  # driver transform type (LOC_X, LOC_Z, ...) for panel bones


@dataclass(frozen=True, eq=False)
class CharacterScene:
    """Everything a front end needs to build the character (see module docstring).

    Attributes
    ----------
    vertices : (B, 3) float32 — body mesh (with the lashes, teeth and tongue), metres
    loops : (L,) int32 — polygon corners (vertex indices into ``vertices``)
    loop_start, loop_total : (P,) int32 — each polygon's first corner and corner count
    shapes : tuple of str — the shape keys, in order
    shape_offsets : (S, B, 3) float32 — per-vertex offsets of each shape
    eyes : {"L"|"R": (vertices (E, 3), loops, loop_start, loop_total)} — eyeballs with an iris
    head_weights : (B,) float32 — skin weight of each body vertex to the neck bone
    colours : (B, 4) float32 — linear RGBA per body vertex (skin, eyebrows, lips;
        :mod:`facecast.character.look`), as Workbench shows them
    lit_colours : (B, 4) float32 — the same for EEVEE's and Cycles' material (the inside of
        the mouth and the tongue lighter: those engines shadow them)
    mouth_light : (3,) float64 — where the small light inside the mouth goes (None: no teeth)
    eye_colours : {"L"|"R": (E, 4) float32} — sclera, iris and pupil per eye vertex
    materials : {"skin"|"eye": {Principled BSDF input: value}} — MPFB2's surface settings
    bones : tuple of BoneSpec
    drivers : tuple of ShapeDriver
    targets : {rig channel: ChannelTarget}
    """

    rig: ControlRig
    vertices: np.ndarray
    loops: np.ndarray
    loop_start: np.ndarray
    loop_total: np.ndarray
    shapes: tuple[str, ...]
    shape_offsets: np.ndarray
    eyes: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
    head_weights: np.ndarray
    bones: tuple[BoneSpec, ...]
    drivers: tuple[ShapeDriver, ...]
    targets: dict[str, ChannelTarget]
    credits: str = ""
    colours: np.ndarray | None = None
    lit_colours: np.ndarray | None = None
    mouth_light: np.ndarray | None = None
    eye_colours: dict[str, np.ndarray] = field(default_factory=dict)
    materials: dict[str, dict[str, float]] = field(default_factory=dict)

    def shape_weights(self, values: np.ndarray) -> np.ndarray:
        """(F, C) rig values → (F, S) shape-key values, as the drivers compute them."""
        v = np.atleast_2d(np.asarray(values, dtype=np.float32))
        out = np.zeros((len(v), len(self.shapes)), np.float32)
        where = {name: s for s, name in enumerate(self.shapes)}
        for d in self.drivers:  # only driven shapes have drivers: match them by name
            s = where[d.shape]
            for channel, k, lo, hi in d.terms:
                out[:, s] += np.clip(np.float32(k) * v[:, self.rig.index[channel]], lo, hi)
        return np.clip(out, 0.0, 1.0)


def _xyz(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _polygons(faces: np.ndarray, keep: np.ndarray, remap: np.ndarray):
    faces = faces[np.all((faces < 0) | keep[np.maximum(faces, 0)], axis=1)]
    total = np.where(faces[:, 3] >= 0, 4, 3).astype(np.int32)
    loops = remap[faces[faces >= 0]].astype(np.int32)  # row-major: each face's corners in order
    start = np.concatenate([[0], np.cumsum(total)[:-1]]).astype(np.int32)
    return loops, start, total


def _submesh(vertices: np.ndarray, faces: np.ndarray, index: np.ndarray):
    keep = np.zeros(len(vertices), bool)
    keep[index] = True
    remap = np.full(len(vertices), -1, np.int64)
    remap[index] = np.arange(len(index))
    loops, start, total = _polygons(faces, keep, remap)
    return vertices[index].astype(np.float32), loops, start, total


def _panel_bones(rig: ControlRig, origin: np.ndarray) -> list[BoneSpec]:
    bones = [
        BoneSpec(
            "FaceBoard",
            _xyz(origin + np.array([0.0, 0.0, -BOARD_SIZE / 2])),
            _xyz(origin + np.array([0.0, 0.0, BOARD_SIZE / 2])),
        )
    ]
    n = len(rig.controls)
    cols = max(1, math.ceil(math.sqrt(n)))
    for i, c in enumerate(rig.controls):
        pos = c.info.get("panel_position")
        if pos is None:  # a plain grid, row by row from the top
            pos = ((i % cols) / max(cols - 1, 1) * 2 - 1, 1 - (i // cols) / max(cols - 1, 1) * 2)
        x = origin[0] + float(pos[0]) * BOARD_SIZE / 2
        z = origin[2] + float(pos[1]) * BOARD_SIZE / 2
        head = (float(x), float(origin[1]), float(z))
        tail = (float(x), float(origin[1]) - BOARD_BONE, float(z))
        bones.append(BoneSpec(c.name, head, tail, math.pi, "FaceBoard", dict(c.axes)))
    return bones


def _bone_name(b) -> str:
    return b.info.get("blender_bone", b.name)


def _fixed_bones(rig: ControlRig, pivot: np.ndarray, eye_centres: np.ndarray) -> list[BoneSpec]:
    """The rig's jaw, neck and eye bones, resting with the identity orientation."""
    out = []
    has_head = any(x.name == "head" for x in rig.bones)
    for b in rig.bones:
        if b.name == "head":
            head = pivot
        elif b.name.startswith("eye_"):
            head = eye_centres[0 if b.name.endswith("L") else 1]
        else:  # the jaw and anything else: at the neck joint, slightly forward
            head = pivot + np.array([0.0, -0.03, 0.02])
        parent = None if b.name == "head" or not has_head else "Neck"
        quat = b.info.get("rotation_mode") == "QUATERNION"
        out.append(
            BoneSpec(
                _bone_name(b), _xyz(head), _xyz(head + np.array([0.0, 0.04, 0.0])), 0.0, parent,
                rotation_mode="QUATERNION" if quat else "XYZ", deform=b.name == "head",
            )
        )  # fmt: skip
    return out


def gaze_direction(pitch_deg: np.ndarray, yaw_deg: np.ndarray) -> np.ndarray:
    """(F, 3) unit view directions of an eye bone posed with Euler XYZ (pitch about x, yaw about
    z, degrees) from rest looking along −y (the face looks at −y):
    R_z(yaw) R_x(pitch) (0, −1, 0)."""
    p = np.radians(np.asarray(pitch_deg, np.float64))
    y = np.radians(np.asarray(yaw_deg, np.float64))
    return np.stack([np.cos(p) * np.sin(y), -np.cos(p) * np.cos(y), -np.sin(p)], axis=-1)


def gaze_target(eyes_deg: np.ndarray, distance: float = GAZE_DISTANCE) -> np.ndarray:
    """(F, 3) pose location of the ``Gaze`` bone (resting ``distance`` in front of the point
    between the eyes, identity orientation) that makes both eyes look where the eye-bone
    angles ``eyes_deg`` (F, 4: left pitch, left yaw, right pitch, right yaw, degrees, the rig's
    eye channels) point: the mean of the two view directions at ``distance``."""
    e = np.asarray(eyes_deg, np.float64)
    d = (gaze_direction(e[:, 0], e[:, 1]) + gaze_direction(e[:, 2], e[:, 3])) / 2
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return distance * (d - np.array([0.0, -1.0, 0.0]))


def channel_targets(rig: ControlRig) -> dict[str, ChannelTarget]:
    """Where each rig channel lives on the armature built by :func:`character_scene`."""
    targets: dict[str, ChannelTarget] = {}
    for c in rig.controls:
        for axis in c.axes:
            name = f"{c.name}.{axis}"
            targets[name] = ChannelTarget(
                name, "bone", c.name, f'pose.bones["{c.name}"].location', "xyz".index(axis), 1.0,
                f"LOC_{axis.upper()}",
            )  # fmt: skip
    for p in rig.properties:
        targets[p.name] = ChannelTarget(p.name, "property", None, f'["{p.name}"]', 0)
    for b in rig.bones:
        bone = _bone_name(b)
        quat = b.info.get("rotation_mode") == "QUATERNION"
        for ch, spec in b.channels.items():
            name = f"{b.name}.{ch}"
            if quat:
                path, index, scale = (
                    f'pose.bones["{bone}"].rotation_quaternion',
                    "wxyz".index(ch[-1]),
                    1.0,
                )
            else:
                index = {"rot_x": 0, "rot_y": 1, "rot_z": 2, "pitch": 0, "yaw": 2}[ch]
                scale = math.radians(1.0) if spec.get("unit") == "deg" else 1.0
                path = f'pose.bones["{bone}"].rotation_euler'
            targets[name] = ChannelTarget(name, "bone", bone, path, index, scale)
    return targets


@dataclass(frozen=True, eq=False)
class BoardScene:
    """The face board alone (for a character that already has its shape keys)."""

    rig: ControlRig
    bones: tuple[BoneSpec, ...]
    drivers: tuple[ShapeDriver, ...]
    targets: dict[str, ChannelTarget]


def board_scene(
    rig: ControlRig, pivot, eye_centres, shapes: Sequence[str] | None = None
) -> BoardScene:
    """The face-board armature and drivers for a head whose neck joint is at ``pivot`` and eyes
    at ``eye_centres`` (2, 3); drivers only for ``shapes`` (default: every driven shape)."""
    pivot = np.asarray(pivot, np.float64)
    bones = _panel_bones(rig, pivot + np.array(BOARD_OFFSET))
    bones += _fixed_bones(rig, pivot, np.asarray(eye_centres, np.float64))
    driven = [d.shape for d in rig.drivers]
    keep = list(dict.fromkeys(driven if shapes is None else [x for x in shapes if x in driven]))
    terms: dict[str, list] = {x: [] for x in keep}
    for d in rig.drivers:
        if d.shape in terms:
            terms[d.shape].append((d.channel, float(d.k), float(d.min), float(d.max)))
    drivers = tuple(ShapeDriver(x, tuple(terms[x])) for x in keep)
    return BoardScene(rig, tuple(bones), drivers, channel_targets(rig))


def _crown_offsets(assets, teeth, shapes: Sequence[str]) -> np.ndarray:
    """(S, T, 3) offsets of the crowns for each of ``shapes``: as their helper band moves."""
    out = np.zeros((len(shapes), len(teeth.vertices), 3), np.float32)
    moved = np.zeros((len(assets.vertices), 3), np.float32)
    for s, name in enumerate(shapes):
        idx, d = assets.shape(name)
        moved[idx] = d
        for jaw, band in enumerate(teeth.bands):
            mine = teeth.jaw == jaw
            out[s, mine] = follow(assets.vertices[band], moved[band], teeth.vertices[mine])
        moved[idx] = 0.0
    return out


def character_scene(
    model: FaceModel, rig: ControlRig, extra_shapes: Sequence[str] = ()
) -> CharacterScene:
    """The scene description of ``model``'s character with ``rig``'s face board; shapes named in
    ``extra_shapes`` (of the model's) are added as shape keys without drivers (the ``--direct``
    render keys every ARKit shape itself)."""
    a = model.assets
    # the body and the helper geometry the face units move with it: the upper lashes and the
    # tongue (lowered onto the floor of the mouth: TONGUE_OFFSET); then the crowns built inside
    # the helper teeth, which move as their band does
    parts = [a.parts[k] for k in SHOWN_PARTS if k in a.parts]
    body = np.concatenate([a.body, *parts]).astype(np.int64)
    vertices, loops, start, total = _submesh(a.vertices, a.faces, body)
    tongue = np.isin(body, a.parts.get("tongue", []))
    vertices[tongue] += np.asarray(TONGUE_OFFSET, vertices.dtype)
    wanted = {d.shape for d in rig.drivers} | (set(extra_shapes) & set(model.shape_names))
    driven = sorted(wanted, key=model.shape_names.index)
    where = np.full(len(a.vertices), -1, np.int64)
    where[body] = np.arange(len(body))
    offsets = np.zeros((len(driven), len(body), 3), np.float32)
    for s, name in enumerate(driven):
        idx, d = a.shape(name)
        ok = where[idx] >= 0
        offsets[s, where[idx[ok]]] = d[ok]
    head_weights = a.head_weights[body].astype(np.float32)
    colours, lit_colours = skin_colours(a, body), skin_colours(a, body, lit=True)
    teeth = build_teeth(a.vertices, a.faces, a.parts.get("teeth", []))
    if teeth is not None:
        offsets = np.concatenate([offsets, _crown_offsets(a, teeth, driven)], axis=1)
        start = np.concatenate([start, teeth.loop_start + len(loops)])
        loops = np.concatenate([loops, teeth.loops + len(vertices)]).astype(np.int32)
        vertices = np.concatenate([vertices, teeth.vertices])
        total = np.concatenate([total, teeth.loop_total]).astype(np.int32)
        jaw_weight = [a.head_weights[band].mean() for band in teeth.bands]
        head_weights = np.concatenate([head_weights, np.take(jaw_weight, teeth.jaw)])
        head_weights = head_weights.astype(np.float32)
        crowns = teeth_colours(teeth.height)  # the same lit and unlit
        colours, lit_colours = (
            np.concatenate([colours, crowns]),
            np.concatenate([lit_colours, crowns]),
        )
    eyes, eye_colours = {}, {}
    for k, side in enumerate(("L", "R")):
        *mesh, eye_colours[side] = eyeball(a.eye_centres[k], eye_radius(a, side))
        eyes[side] = tuple(mesh)
    board = board_scene(rig, a.head_pivot, a.eye_centres, driven)
    return CharacterScene(
        rig=rig,
        vertices=vertices,
        loops=loops,
        loop_start=start,
        loop_total=total,
        shapes=tuple(driven),
        shape_offsets=offsets,
        eyes=eyes,
        head_weights=head_weights,
        bones=board.bones,
        drivers=board.drivers,
        targets=board.targets,
        credits=str(a.info.get("credits", "")),
        colours=colours,
        lit_colours=lit_colours,
        mouth_light=mouth_light_position(a),
        eye_colours=eye_colours,
        materials=mpfb_materials(),
    )
