"""Recording frames into a meshcat animation within a frame budget (decimated as it grows)."""

from __future__ import annotations

import math

import numpy as np
from meshcat.animation import Animation, AnimationClip, AnimationTrack
from meshcat.path import Path as MeshcatPath

from ..._validation import check_count, check_positive
from . import shapes

DEFAULT_BUDGET = 3600
"""Frames a recording keeps at most: two minutes at 30 fps, then every other frame, and so on."""


class Recording:
    r"""Frames of a run, one per 1/fps, kept as arrays, within a budget of frames.

    A frame costs a few list appends: the node ids of its transforms, the transforms (k, 4, 4)
    and its visibility flags; every :attr:`CHUNK` frames the transforms are split, all at once,
    into position, quaternion and scale (what an animation stores, rounded to 1e-6).

    **Budget.** When the frames span more than ``budget`` frames, the recording halves its
    rate: frame :math:`f` becomes :math:`\lceil f/2 \rceil` at ``fps / 2``, keeping for every
    node the last state of the two frames merged, so that the state at a new frame is that of
    the old frame twice its number. A run of any length then keeps between ``budget / 2`` and
    ``budget`` frames of every node: memory and the exported replay are bounded by the budget,
    not by the run's length (a 1-hour run at 30 fps with the default budget is replayed at
    30/32 fps).

    The animation (:meth:`tracks`, :meth:`animation`) keys every track where its value
    changes, with a key just before the change holding the old value, so that the browser's
    interpolation does not drift between two distant keys; a visibility track starts hidden at
    frame 0 when its node appears later.

    Args:
        root: the meshcat path the node paths are relative to.
        fps: frames per second of simulated (or wall-clock) time.
        budget: most frames kept (at least 2).

    Raises:
        InputError: a non-positive ``fps`` or a budget below 2.
    """

    CHUNK = 128
    PROPERTIES = (
        ("position", "vector3", slice(0, 3)),
        ("quaternion", "quaternion", slice(3, 7)),
        ("scale", "vector3", slice(7, 10)),
    )

    def __init__(self, root: MeshcatPath, fps: float, budget: int = DEFAULT_BUDGET) -> None:
        fps = check_positive(fps, "fps")
        budget = check_count(budget, "budget", minimum=2)
        self.root = root
        self.fps = fps
        self.budget = int(budget)
        self.decimation = 1
        """How many of the original frames one kept frame stands for (a power of 2)."""
        self.start_wall: float | None = None
        self.start_t: float | None = None
        self.last_frame = -1
        self.frames = 0
        """Frames added so far (before decimation)."""
        self._ids: dict[str, int] = {}
        self._id_cache: dict[tuple[str, ...], np.ndarray] = {}
        self._raw: list[tuple[int, np.ndarray, np.ndarray]] = []  # frame, ids, matrices
        self._rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # ids, frames, values
        self._flags: list[tuple[int, np.ndarray, np.ndarray]] = []  # frame, ids, visible
        self._flag_rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._built: tuple[int, dict] | None = None

    def __repr__(self) -> str:
        return (
            f"Recording(frames={self.frames}, kept={self.last_frame + 1}, "
            f"fps={self.fps:g}, budget={self.budget})"
        )

    # ------------------------------------------------------------------ adding frames
    def frame(self, t, now: float) -> int | None:
        """The frame number of time ``t`` (or of the wall clock ``now``), None if taken."""
        if t is None:
            if self.start_wall is None:
                self.start_wall = now
            elapsed = now - self.start_wall
        else:
            if self.start_t is None:
                self.start_t = float(t)
            elapsed = float(t) - self.start_t
        frame = math.floor(elapsed * self.fps + 1e-9)
        return frame if frame > self.last_frame else None

    def add(self, frame: int, paths: tuple[str, ...], matrices: np.ndarray, visible) -> None:
        """Add a frame: node paths, their transforms (k, 4, 4) and visibility flags."""
        self.last_frame = frame
        self.frames += 1
        if len(paths):
            self._raw.append((frame, self._node_ids(paths), matrices))
        if visible:
            keys = tuple(visible)
            flags = np.fromiter(visible.values(), dtype=bool, count=len(keys))
            self._flags.append((frame, self._node_ids(keys), flags))
        if len(self._raw) >= self.CHUNK or len(self._flags) >= self.CHUNK:
            self._compact()
        while self.last_frame + 1 > self.budget:
            self._decimate()

    def _node_ids(self, paths: tuple[str, ...]) -> np.ndarray:
        ids = self._id_cache.get(paths)
        if ids is None:
            registry = self._ids
            ids = np.array([registry.setdefault(p, len(registry)) for p in paths], dtype=np.int64)
            if len(self._id_cache) > 256:
                self._id_cache.clear()
            self._id_cache[paths] = ids
        return ids

    def _compact(self) -> None:
        """Move the waiting frames into the row arrays (transforms split in one pass)."""
        if self._raw:
            ids = np.concatenate([r[1] for r in self._raw])
            frames = np.concatenate([np.full(len(r[1]), r[0], dtype=np.int64) for r in self._raw])
            matrices = np.concatenate([r[2] for r in self._raw])
            self._raw = []
            position, quaternion, scale = shapes.decompose_many(matrices)
            values = np.round(np.concatenate([position, quaternion, scale], axis=1), 6)
            self._rows = _append(self._rows, (ids, frames, values))
        if self._flags:
            ids = np.concatenate([f[1] for f in self._flags])
            frames = np.concatenate([np.full(len(f[1]), f[0], dtype=np.int64) for f in self._flags])
            flags = np.concatenate([f[2] for f in self._flags])
            self._flags = []
            self._flag_rows = _append(self._flag_rows, (ids, frames, flags))

    def _decimate(self) -> None:
        """Halve the rate: frame f becomes ceil(f / 2); per node, the later of two states."""
        self._compact()
        self._rows = _merge_frames(self._rows)
        self._flag_rows = _merge_frames(self._flag_rows)
        self.fps /= 2.0
        self.decimation *= 2
        self.last_frame = (self.last_frame + 1) // 2
        # a new frame is due once the clock passes the next kept frame
        self._built = None

    # ------------------------------------------------------------------ the animation
    def rows(self) -> int:
        """Rows held (one per node and kept frame): what memory grows with."""
        self._compact()
        return sum(0 if r is None else len(r[0]) for r in (self._rows, self._flag_rows))

    def tracks(self) -> dict[str, dict[str, AnimationTrack]]:
        """Per node path (relative to ``root``): its tracks, frames and values as arrays."""
        if self._built is not None and self._built[0] == self.frames:
            return self._built[1]
        self._compact()
        tracks: dict[int, dict[str, AnimationTrack]] = {}
        if self._rows is not None:
            ids, frames, values = self._rows
            order = np.argsort(ids, kind="stable")  # by node, each in frame order
            ids, frames, values = ids[order], frames[order], values[order]
            for prop, jstype, columns in self.PROPERTIES:
                _add_tracks(tracks, prop, jstype, ids, frames, values[:, columns])
        if self._flag_rows is not None:
            ids, frames, flags = self._flag_rows
            order = np.argsort(ids, kind="stable")
            ids, frames, flags = ids[order], frames[order], flags[order]
            # a node that appears after frame 0 is hidden until then
            first = np.ones(len(ids), dtype=bool)
            first[1:] = ids[1:] != ids[:-1]
            late = np.flatnonzero(first & (frames > 0))
            ids = np.insert(ids, late, ids[late])
            frames = np.insert(frames, late, 0)
            flags = np.insert(flags, late, False)
            _add_tracks(tracks, "visible", "boolean", ids, frames, flags)
        names = {i: p for p, i in self._ids.items()}
        built = {names[node]: tracks[node] for node in sorted(tracks)}
        self._built = (self.frames, built)
        return built

    def array_animation(self) -> Animation:
        """The recording as a meshcat ``Animation`` whose tracks hold arrays (for packing)."""
        animation = Animation(default_framerate=self.fps)
        for relative, node_tracks in self.tracks().items():
            clip = AnimationClip(fps=self.fps)
            clip.tracks = node_tracks
            animation.clips[self.root.append(relative)] = clip
        return animation

    def animation(self) -> Animation:
        """The recording as a meshcat ``Animation`` with lists, as meshcat builds them."""
        animation = Animation(default_framerate=self.fps)
        for relative, node_tracks in self.tracks().items():
            clip = AnimationClip(fps=self.fps)
            clip.tracks = {
                name: AnimationTrack(
                    name, track.jstype, track.frames.tolist(), track.values.tolist()
                )
                for name, track in node_tracks.items()
            }
            animation.clips[self.root.append(relative)] = clip
        return animation


def _append(rows, new):
    if rows is None:
        return new
    return tuple(np.concatenate([a, b]) for a, b in zip(rows, new, strict=True))


def _merge_frames(rows):
    """Rows (ids, frames, values) with frames f -> ceil(f / 2), the last row per node and frame."""
    if rows is None or not len(rows[0]):
        return rows
    ids, frames, values = rows
    frames = (frames + 1) // 2
    order = np.lexsort((np.arange(len(ids)), frames, ids))  # by node, frame, then arrival
    ids, frames, values = ids[order], frames[order], values[order]
    last = np.ones(len(ids), dtype=bool)
    last[:-1] = (ids[1:] != ids[:-1]) | (frames[1:] != frames[:-1])
    return ids[last], frames[last], values[last]


def _add_tracks(tracks: dict, prop: str, jstype: str, ids, frames, values) -> None:
    """Key one property of every node: rows sorted by node, then frame; values (r,) or (r, d).

    A row is keyed where its value differs from the node's previous row (or is its first);
    when the node's previous key is more than one frame earlier, a key one frame before the
    change holds the previous value. Tracks hold arrays.
    """
    if not len(ids):
        return
    first = np.ones(len(ids), dtype=bool)
    first[1:] = ids[1:] != ids[:-1]
    differs = values[1:] != values[:-1]
    if differs.ndim > 1:
        differs = np.any(differs, axis=1)
    change = first.copy()
    change[1:] |= differs
    rows = np.flatnonzero(change)
    previous = np.empty_like(rows)
    previous[1:] = rows[:-1]
    previous[:1] = rows[:1]
    hold = ~first[rows] & (frames[previous] < frames[rows] - 1)
    held = rows[hold]
    # keys: a hold key (frame - 1, the previous row's value) before each change that needs one
    key_rows = np.concatenate([rows, held - 1])
    key_frames = np.concatenate([frames[rows], frames[held] - 1])
    key_order = np.concatenate([2 * np.arange(len(rows)) + 1, 2 * np.flatnonzero(hold)])
    order = np.argsort(key_order, kind="stable")
    key_rows, key_frames = key_rows[order], key_frames[order]
    key_ids = ids[key_rows]
    key_values = values[key_rows]
    starts = np.flatnonzero(np.r_[True, key_ids[1:] != key_ids[:-1]])
    ends = np.r_[starts[1:], len(key_rows)]
    for node, start, end in zip(key_ids[starts].tolist(), starts, ends, strict=True):
        tracks.setdefault(node, {})[prop] = AnimationTrack(
            prop, jstype, key_frames[start:end], key_values[start:end]
        )
