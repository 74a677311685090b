"""The retargeter: tracker frames → rig channel values (paper §4, mhx-face-panel.md §9).

Per frame, with source weights ``w`` (clamped to the input range):

1. ``d = Σ_c w_c · V_c`` for every control (one matrix product; inputs of another schema are
   converted through the schema tables, folded into the same matrix);
2. per component, ``d ← sign(d) · log_base(1 + |d|)`` (paper: base 3.5);
3. derived properties from the compressed values, e.g.
   ``mouth_retraction = clamp(−1.8 · (PMouth_R.z + PMouth_L.z) / 2, 0, 1)``;
4. every channel clamped to its rig limits (locked axes are not rig channels, so they stay 0);
5. bone channels linear in the source (``Jaw.rot_z = 5·JawLeft − 5·JawRight`` degrees), the head
   quaternion with its axes' signs flipped (``M q M⁻¹``, ``M = diag(1, −1, −1)``) and the eye angles
   (rig ``eye.pitch = θ``, ``eye.yaw = −φ`` from the tracker's pitch θ and yaw φ, degrees);
6. untracked frames hold the last tracked pose; frames before any tracked frame are neutral.

Steps 1 and 5 are linear, so they are a single ``(F, K + 9) @ (K + 9, C)`` product: the input buffer
holds the clamped weights, the head quaternion, the eye angles and a constant 1 (for the neutral
values of channels no step drives). One implementation serves batches ``(F, K)`` and live frames
``(1, K)``; there is no Python loop over frames or channels. Long batches are processed in blocks
of :data:`BLOCK` frames so that the work arrays stay in cache.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from facecast.channels import Schema, conversion_matrix, get_schema
from facecast.errors import MappingError
from facecast.frames import FrameBatch
from facecast.retarget.mapping import DEFAULT_MAPPING, Mapping, load_mapping
from facecast.rig import ControlRig, load_rig

__all__ = ["Plan", "Retargeter", "RigFrames", "retarget"]

_EXTRA = 9  # head quaternion (4) + eye angles (4) + constant 1


@dataclass(frozen=True, eq=False)
class RigFrames:
    """Rig channel values per frame.

    Attributes
    ----------
    time : (F,) float64
        Seconds, as in the input frames.
    tracked : (F,) bool
        The input's tracking flag (untracked frames hold the last tracked pose).
    values : (F, C) float32
        One column per ``rig.channels`` entry.
    rig : ControlRig
        The rig whose channels the columns are.
    """

    time: np.ndarray
    tracked: np.ndarray
    values: np.ndarray
    rig: ControlRig

    def __len__(self) -> int:
        return self.time.shape[0]

    @property
    def channels(self) -> tuple[str, ...]:
        """Rig channel names, one per column of ``values``."""
        return self.rig.channels

    def column(self, name: str) -> np.ndarray:
        """The (F,) float32 values of one rig channel."""
        return self.values[:, self.rig.index[name]]


@dataclass(frozen=True, eq=False)
class Plan:
    """A mapping compiled for one rig and one input schema (all arrays ready for the hot path)."""

    schema: Schema
    matrix: np.ndarray  # (K + 9, C) float32
    clamp_in: tuple[np.float32, np.float32] | None
    n_control: int
    log_scale: np.float32 | None  # 1 / ln(base)
    gain: np.ndarray | None  # (n_control,) float32: range_gain after compression; None when off
    derived_matrix: np.ndarray | None  # (n_control, D) float32
    derived_cols: np.ndarray  # (D,) intp
    derived_lo: np.ndarray  # (D,) float32
    derived_hi: np.ndarray
    limit_lo: np.ndarray | None  # (C,) float32; None when limits are off
    limit_hi: np.ndarray | None
    extra: tuple[tuple[int, float, float], ...]
    hold: bool
    neutral: np.ndarray  # (C,) float32


def _channel(rig: ControlRig, name: str, where: str) -> int:
    try:
        return rig.index[name]
    except KeyError:
        raise MappingError(f"rig {rig.id} has no channel {name!r}", column=where) from None


def compile_plan(mapping: Mapping, rig: ControlRig, schema: Schema | str) -> Plan:
    """Compile ``mapping`` for ``rig`` and frames of ``schema``.

    Raises
    ------
    MappingError
        An entry or step names a control or channel the rig does not have, or no conversion
        leads from ``schema`` to the mapping's source schema.
    """
    schema = get_schema(schema)
    src_schema = get_schema(mapping.source_schema)
    steps = mapping.steps
    n_ch = len(rig.channels)
    n_ctrl = rig.n_control_channels

    # Rows in the mapping's name space: one per source channel name that has entries or terms.
    row_names = list(dict.fromkeys([e.source for e in mapping.entries]))
    for b in steps.bone_linear:
        row_names += [s for s in b.terms if s not in row_names]
    rows = np.zeros((len(row_names), n_ch), dtype=np.float64)
    row_of = {n: i for i, n in enumerate(row_names)}
    for i, e in enumerate(mapping.entries):
        if e.control not in rig.control_index:
            raise MappingError(
                f"rig {rig.id} has no control {e.control!r}", column=f"entries[{i}].control"
            )
        control = rig.controls[rig.control_index[e.control]]
        for axis, value in zip("xyz", e.offset, strict=True):
            if axis in control.axes:  # locked axes are not channels: their offsets are dropped
                rows[row_of[e.source], rig.index[f"{e.control}.{axis}"]] += value
    bone_cols = []
    for i, b in enumerate(steps.bone_linear):
        col = _channel(rig, b.channel, f"steps.bone_linear[{i}].channel")
        if col < n_ctrl:
            raise MappingError("bone_linear must target a bone channel", column=b.channel)
        bone_cols.append(col)
        for src, gain in b.terms.items():
            rows[row_of[src], col] += gain

    # Input channels → rows: by name inside the name space, else through the schema tables.
    if schema.name_space == src_schema.name_space:
        to_rows = np.zeros((len(schema), len(row_names)))
        for name, r in row_of.items():
            if name in schema.index:
                to_rows[schema.index[name], r] = 1.0
    else:
        try:
            conv = conversion_matrix(schema, src_schema)
        except Exception as e:
            raise MappingError(
                f"mapping {mapping.id} takes {src_schema.id}; cannot convert from {schema.id}: {e}"
            ) from e
        pick = np.zeros((len(src_schema), len(row_names)))
        for name, r in row_of.items():
            if name in src_schema.index:
                pick[src_schema.index[name], r] = 1.0
        to_rows = conv @ pick
    k = len(schema)
    matrix = np.zeros((k + _EXTRA, n_ch), dtype=np.float64)
    matrix[:k] = to_rows @ rows

    driven = np.zeros(n_ch, dtype=bool)
    driven[:n_ctrl] = True
    driven[bone_cols] = True
    head = steps.head
    if head.enabled:
        cols = [_channel(rig, f"{head.bone}.q{c}", "steps.head.bone") for c in "wxyz"]
        signs = [1.0, *head.axis_signs]
        for j, (col, sign) in enumerate(zip(cols, signs, strict=True)):
            matrix[k + j, col] = sign
        driven[cols] = True
    gaze = steps.gaze
    if gaze.enabled:
        left, right = gaze.bones
        cols = [
            _channel(rig, f"{bone}.{c}", "steps.gaze.bones")
            for bone in (left, right)
            for c in ("pitch", "yaw")
        ]
        # FrameBatch.eyes columns: left pitch, left yaw, right pitch, right yaw.
        src = {"each": (0, 1, 2, 3), "left": (0, 1, 0, 1), "right": (2, 3, 2, 3)}[gaze.source_eye]
        signs = (gaze.pitch_sign, gaze.yaw_sign) * 2
        for col, s_row, sign in zip(cols, src, signs, strict=True):
            matrix[k + 4 + s_row, col] += sign
        driven[cols] = True

    derived = steps.derived
    d_matrix = np.zeros((n_ctrl, len(derived)), dtype=np.float32)
    d_cols, d_lo, d_hi = [], [], []
    lo_all, hi_all = rig.limits
    for j, d in enumerate(derived):
        col = _channel(rig, d.property, f"steps.derived[{j}].property")
        if not n_ctrl <= col < n_ctrl + len(rig.properties):
            raise MappingError(f"{d.property!r} is not a rig property", column="steps.derived")
        for name in d.mean_of:
            c = _channel(rig, name, f"steps.derived[{j}].mean_of")
            if c >= n_ctrl:
                raise MappingError(f"{name!r} is not a control channel", column="steps.derived")
            d_matrix[c, j] += d.gain / len(d.mean_of)
        d_cols.append(col)
        d_lo.append(lo_all[col])
        d_hi.append(hi_all[col])
        driven[col] = True
    neutral = rig.neutral.astype(np.float32)
    matrix[k + 8, ~driven] = neutral[~driven]

    extra = []
    for j, c in enumerate(steps.extra_clamps):
        if c.enabled:
            col = _channel(rig, c.channel, f"steps.extra_clamps[{j}].channel")
            extra.append(
                (col, -math.inf if c.min is None else c.min, math.inf if c.max is None else c.max)
            )

    gain = None
    rg = steps.range_gain
    if rg.enabled and rg.controls:
        gain = np.ones(n_ctrl, dtype=np.float32)
        names = {c.name for c in rig.controls}
        for name in rg.controls:
            if name not in names:
                raise MappingError(f"rig {rig.id} has no control {name!r}",
                                   column="steps.range_gain.controls")  # fmt: skip
            for j, ch in enumerate(rig.channels[:n_ctrl]):
                if ch.split(".")[0] == name:
                    gain[j] = rg.gain
    clamp = steps.input_clamp
    comp = steps.log_compression
    limits = steps.limits.enabled
    return Plan(
        schema=schema,
        matrix=np.ascontiguousarray(matrix, dtype=np.float32),
        clamp_in=(np.float32(clamp.min), np.float32(clamp.max)) if clamp.enabled else None,
        n_control=n_ctrl,
        log_scale=np.float32(1.0 / math.log(comp.base)) if comp.enabled else None,
        gain=gain,
        derived_matrix=d_matrix if derived else None,
        derived_cols=np.array(d_cols, dtype=np.intp),
        derived_lo=np.array(d_lo, dtype=np.float32),
        derived_hi=np.array(d_hi, dtype=np.float32),
        limit_lo=lo_all.astype(np.float32) if limits else None,
        limit_hi=hi_all.astype(np.float32) if limits else None,
        extra=tuple(extra),
        hold=steps.hold_untracked.enabled,
        neutral=neutral,
    )


#: Frames per block: the hot path runs block by block so its scratch arrays stay in cache.
BLOCK = 8192


class Scratch:
    """Reusable work arrays for :func:`apply_plan` (one per thread; a Retargeter owns one)."""

    def __init__(self) -> None:
        self.buf = np.empty((0, 0), dtype=np.float32)
        self.mag = np.empty((0, 0), dtype=np.float32)

    def get(self, rows: int, k: int, n_control: int) -> tuple[np.ndarray, np.ndarray]:
        """Work arrays of at least ``rows`` rows: input buffer (K + 9 columns), magnitudes."""
        if self.buf.shape[0] < rows or self.buf.shape[1] != k + _EXTRA:
            self.buf = np.empty((rows, k + _EXTRA), dtype=np.float32)
            self.buf[:, k + 8] = 1.0
        if self.mag.shape[0] < rows or self.mag.shape[1] != n_control:
            self.mag = np.empty((rows, n_control), dtype=np.float32)
        return self.buf, self.mag


def apply_plan(
    plan: Plan, batch: FrameBatch, last: np.ndarray, scratch: Scratch | None = None
) -> np.ndarray:
    """Run a compiled plan on a batch.

    Parameters
    ----------
    plan : Plan
        From :func:`compile_plan` for ``batch.schema``.
    batch : FrameBatch
        F frames.
    last : (C,) float32
        The pose untracked frames at the start of the batch hold (the neutral pose for a new take).
    scratch : Scratch, optional
        Work arrays to reuse between calls (live use); fresh ones otherwise.

    Returns
    -------
    (F, C) float32
        Rig channel values.
    """
    n, k = batch.weights.shape
    buf, mag = (scratch or Scratch()).get(min(n, BLOCK), k, plan.n_control)
    if n <= BLOCK:  # one block (every live call): the product allocates the result itself
        out = _block(plan, batch.weights, batch.head_rotation, batch.eyes, buf[:n], mag[:n], None)
    else:
        out = np.empty((n, plan.matrix.shape[1]), dtype=np.float32)
        for start in range(0, n, BLOCK):  # blocks of frames, not frames: each step vectorised
            stop = min(n, start + BLOCK)
            m = stop - start
            _block(
                plan,
                batch.weights[start:stop],
                batch.head_rotation[start:stop],
                batch.eyes[start:stop],
                buf[:m],
                mag[:m],
                out[start:stop],
            )
    if plan.hold:
        tracked = batch.tracked
        if not (tracked[0] if n == 1 else tracked.all()):
            # untracked rows take the last tracked row (or ``last``), in place
            idx = np.where(tracked, np.arange(n), -1)
            np.maximum.accumulate(idx, out=idx)
            miss = np.flatnonzero(~tracked)
            src = idx[miss]
            out[miss] = np.where((src >= 0)[:, None], out[np.maximum(src, 0)], last)
    return out


def _block(
    plan: Plan,
    weights: np.ndarray,
    head: np.ndarray,
    eyes: np.ndarray,
    x: np.ndarray,
    mg: np.ndarray,
    out: np.ndarray | None,
) -> np.ndarray:
    """Steps 1–5 on one block of frames; writes into ``out`` when given."""
    k = weights.shape[1]
    w = x[:, :k]
    if plan.clamp_in is None:
        w[...] = weights
    else:  # minimum + maximum: cheaper than np.clip on one-frame live batches
        np.minimum(weights, plan.clamp_in[1], out=w)
        np.maximum(w, plan.clamp_in[0], out=w)
    x[:, k : k + 4] = head
    x[:, k + 4 : k + 8] = eyes
    if out is None:
        o = np.dot(x, plan.matrix)
    else:
        o = out
        np.dot(x, plan.matrix, out=o)
    ctrl = o[:, : plan.n_control]
    if plan.log_scale is not None:  # paper §4: sign(d) · log_3.5(1 + |d|), per component
        np.abs(ctrl, out=mg)
        np.log1p(mg, out=mg)
        mg *= plan.log_scale
        np.copysign(mg, ctrl, out=ctrl)
    if plan.gain is not None:  # the paper's doubled brow range (range_gain), before the limits
        ctrl *= plan.gain
    if plan.derived_matrix is not None:  # from compressed values, before the limit clamp
        o[:, plan.derived_cols] = ctrl @ plan.derived_matrix
        if plan.limit_lo is None:  # otherwise the limits below clamp them to the same range
            d = o[:, plan.derived_cols]
            o[:, plan.derived_cols] = np.clip(d, plan.derived_lo, plan.derived_hi)
    if plan.limit_lo is not None:
        np.minimum(o, plan.limit_hi, out=o)
        np.maximum(o, plan.limit_lo, out=o)
    for col, lo, hi in plan.extra:
        np.clip(o[:, col], lo, hi, out=o[:, col])
    return o


class Retargeter:
    """Maps tracker frames onto a control rig; keeps the last pose across calls (live use).

    Parameters
    ----------
    mapping : Mapping, preset id or path
        Default :data:`~facecast.retarget.mapping.DEFAULT_MAPPING`.
    rig : ControlRig, rig id or path, optional
        Default: the rig the mapping names.

    Examples
    --------
    >>> r = Retargeter("paper")
    >>> pose = r.process(batch)          # (F, C) values in pose.values
    >>> live = r.process(one_frame)      # same code, F = 1; holds the pose while untracked
    """

    def __init__(
        self,
        mapping: Mapping | str | os.PathLike = DEFAULT_MAPPING,
        rig: ControlRig | str | os.PathLike | None = None,
    ) -> None:
        self.mapping = mapping if isinstance(mapping, Mapping) else load_mapping(mapping)
        if rig is None:
            rig = self.mapping.rig
        self.rig = rig if isinstance(rig, ControlRig) else load_rig(rig)
        self._plans: dict[str, Plan] = {}
        self._scratch = Scratch()
        self.reset()

    @cached_property
    def channels(self) -> tuple[str, ...]:
        """Rig channel names of the output columns."""
        return self.rig.channels

    def reset(self) -> None:
        """Forget the held pose: the next untracked frames are neutral again."""
        self._last = self.rig.neutral.astype(np.float32)

    def plan(self, schema: Schema | str) -> Plan:
        """The compiled plan for frames of ``schema`` (compiled once, then cached)."""
        sid = get_schema(schema).id
        plan = self._plans.get(sid)
        if plan is None:
            plan = self._plans[sid] = compile_plan(self.mapping, self.rig, sid)
        return plan

    def process(self, batch: FrameBatch) -> RigFrames:
        """Retarget a batch (any F, including 1) and remember its last pose."""
        values = apply_plan(self.plan(batch.schema), batch, self._last, self._scratch)
        if len(values):
            self._last = values[-1].copy()
        return RigFrames(batch.time, batch.tracked, values, self.rig)


def retarget(
    batch: FrameBatch,
    mapping: Mapping | str | os.PathLike = DEFAULT_MAPPING,
    rig: ControlRig | str | os.PathLike | None = None,
) -> RigFrames:
    """Retarget a whole take at once (frames before any tracked frame are neutral)."""
    return Retargeter(mapping, rig).process(batch)
