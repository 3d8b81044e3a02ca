"""Packing the viewer's commands as msgpack: many transforms, and long animations, in numpy passes.

The bytes are those ``umsgpack.packb(command.lower())`` makes (meshcat's own encoding), without
building the lowered dictionaries.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np
import umsgpack
from meshcat.commands import SetAnimation


def msgpack_str(text: str) -> bytes:
    """A string as msgpack packs it (the encoding ``umsgpack`` uses)."""
    data = text.encode("utf-8")
    size = len(data)
    if size < 32:
        return bytes([0xA0 | size]) + data
    if size < 1 << 8:
        return b"\xd9" + struct.pack(">B", size) + data
    if size < 1 << 16:
        return b"\xda" + struct.pack(">H", size) + data
    return b"\xdb" + struct.pack(">I", size) + data


_TRANSFORM_HEADERS: dict[str, bytes] = {}


def _transform_header(path: str) -> bytes:
    header = _TRANSFORM_HEADERS.get(path)
    if header is None:
        header = _TRANSFORM_HEADERS[path] = b"".join(
            [
                b"\x83",  # a map of 3: type, path, matrix (SetTransform.lower())
                msgpack_str("type"),
                msgpack_str("set_transform"),
                msgpack_str("path"),
                msgpack_str(path),
                msgpack_str("matrix"),
                b"\xdc\x00\x10",  # an array of 16
            ]
        )
    return header


def pack_transforms(paths: Sequence[str], matrices: np.ndarray) -> list[bytes]:
    """``umsgpack.packb(SetTransform(m, path).lower())`` for many matrices in one numpy pass."""
    matrices = np.asarray(matrices, dtype=float).reshape(-1, 4, 4)
    count = len(matrices)
    body = np.empty((count, 16, 9), dtype=np.uint8)
    body[:, :, 0] = 0xCB  # float 64, big-endian: the column-major matrix
    columns = np.ascontiguousarray(matrices.transpose(0, 2, 1).reshape(count, 16), dtype=">f8")
    body[:, :, 1:] = columns.view(np.uint8).reshape(count, 16, 8)
    raw = body.tobytes()
    size = 16 * 9
    return [
        _transform_header(path) + raw[k * size : (k + 1) * size] for k, path in enumerate(paths)
    ]


def _msgpack_header(size: int, fix: int, limit: int, codes: bytes) -> bytes:
    if size < limit:
        return bytes([fix | size])
    if size < 1 << 16:
        return codes[:1] + struct.pack(">H", size)
    return codes[1:] + struct.pack(">I", size)


def _msgpack_scalar(value) -> bytes:
    """A str, bool, int or float as ``umsgpack`` packs it."""
    if isinstance(value, str):
        return msgpack_str(value)
    if isinstance(value, bool):
        return b"\xc3" if value else b"\xc2"
    if isinstance(value, int) and 0 <= value < 1 << 32:
        return _msgpack_uints(np.array([value]))[0]
    if isinstance(value, float):
        return struct.pack(">Bd", 0xCB, value)
    return umsgpack.packb(value)


def _msgpack_uints(values: np.ndarray) -> list[bytes]:
    """Non-negative integers below 2**32 as msgpack's shortest encodings."""
    out = []
    for v in values.tolist():
        if v < 128:
            out.append(bytes([v]))
        elif v < 1 << 8:
            out.append(b"\xcc" + struct.pack(">B", v))
        elif v < 1 << 16:
            out.append(b"\xcd" + struct.pack(">H", v))
        else:
            out.append(b"\xce" + struct.pack(">I", v))
    return out


_KEY_TIME = b"\x82" + msgpack_str("time")
_KEY_VALUE = msgpack_str("value")


def _pack_keys(frames, values) -> bytes | None:
    """The ``keys`` of an animation track, ``[{"time": f, "value": v}, ...]``, in numpy passes.

    Handles what recordings hold: frames as sorted non-negative ints, values all bools or all
    equally long lists of floats (lists, or arrays (k,) of bools or (k, d) of floats). Anything
    else gives None (for ``umsgpack``).
    """
    count = len(frames)
    if count == 0:
        return b""
    f = np.asarray(frames)
    if f.dtype.kind not in "iu" or f.min() < 0 or f.max() >= 1 << 32 or np.any(f[1:] < f[:-1]):
        return None
    v = values if isinstance(values, np.ndarray) else None
    if v is None and all(type(x) is list for x in values):
        try:
            v = np.asarray(values)
        except ValueError:
            return None
    if (v is not None and v.dtype == bool) or (v is None and all(type(x) is bool for x in values)):
        tail = np.where(np.asarray(values, dtype=bool), 0xC3, 0xC2).astype(np.uint8)[:, None]
    elif v is not None:
        if v.dtype != np.float64 or v.ndim != 2 or v.shape[1] >= 16:
            return None
        d = v.shape[1]
        tail = np.empty((count, 1 + 9 * d), dtype=np.uint8)
        tail[:, 0] = 0x90 | d
        floats = tail[:, 1:].reshape(count, d, 9)
        floats[:, :, 0] = 0xCB
        floats[:, :, 1:] = np.ascontiguousarray(v, dtype=">f8").view(np.uint8).reshape(count, d, 8)
    else:
        return None
    # frames are sorted, so each integer width covers one run of keys
    widths = np.select([f < 128, f < 1 << 8, f < 1 << 16], [1, 2, 3], 5)
    time_key = np.frombuffer(_KEY_TIME, dtype=np.uint8)
    value_key = np.frombuffer(_KEY_VALUE, dtype=np.uint8)
    parts = []
    for width, code in ((1, None), (2, 0xCC), (3, 0xCD), (5, 0xCE)):
        pick = np.flatnonzero(widths == width)
        if not len(pick):
            continue
        k = len(pick)
        big = f[pick].astype(">u4").view(np.uint8).reshape(k, 4)
        number = big[:, 4 - width :] if code is None else big[:, 5 - width :]
        row = np.empty((k, len(time_key) + width + len(value_key) + tail.shape[1]), np.uint8)
        row[:, : len(time_key)] = time_key
        at = len(time_key)
        if code is not None:
            row[:, at] = code
            row[:, at + 1 : at + width] = number
        else:
            row[:, at] = number[:, 0]
        at += width
        row[:, at : at + len(value_key)] = value_key
        row[:, at + len(value_key) :] = tail[pick]
        parts.append((pick[0], row.tobytes()))
    parts.sort()
    return b"".join(part for _, part in parts)


def pack_set_animation(command: SetAnimation) -> bytes:
    """``umsgpack.packb(command.lower())`` without building the lowered dictionaries.

    A long recording holds hundreds of thousands of keys; they are packed track by track with
    numpy (:func:`_pack_keys`), the same bytes ``umsgpack`` makes. Tracks may hold their frames
    and values as arrays (the recording's own), which ``lower()`` could not take.
    """
    s = msgpack_str
    out = [b"\x84", s("type"), s("set_animation"), s("animations")]
    clips = command.animation.clips
    out.append(_msgpack_header(len(clips), 0x90, 16, b"\xdc\xdd"))
    for path, clip in clips.items():
        out += [b"\x82", s("path"), s(path.lower()), s("clip"), b"\x83"]
        out += [s("fps"), _msgpack_scalar(clip.fps), s("name"), s(str(clip.name)), s("tracks")]
        out.append(_msgpack_header(len(clip.tracks), 0x90, 16, b"\xdc\xdd"))
        for track in clip.tracks.values():
            out += [b"\x83", s("name"), s("." + track.name), s("type"), s(str(track.jstype))]
            out += [s("keys"), _msgpack_header(len(track.frames), 0x90, 16, b"\xdc\xdd")]
            keys = _pack_keys(track.frames, track.values)
            if keys is None:
                keys = b"".join(
                    umsgpack.packb({"time": f, "value": v})
                    for f, v in zip(track.frames, track.values, strict=True)
                )
            out.append(keys)
    out += [s("options"), b"\x82", s("play"), _msgpack_scalar(command.play)]
    out += [s("repetitions"), _msgpack_scalar(command.repetitions), s("path"), s("")]
    return b"".join(out)


def pack_command(command) -> tuple[str, str, bytes]:
    """A meshcat command as ``(type, path, packed)``: animations by :func:`pack_set_animation`."""
    if isinstance(command, SetAnimation):  # long recordings: no lowered dictionaries
        return "set_animation", "", pack_set_animation(command)
    data = command.lower()
    return data["type"], data["path"], umsgpack.packb(data)
