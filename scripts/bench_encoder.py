"""The viewer's msgpack encoder against the msgpack C extension and umsgpack, on the real stream.

    python scripts/bench_encoder.py [--duration 20] [--repeat 5]

Records what the demo's viewer sends (``planar_steps``, multiple preview, seed 0, every frame
drawn) for ``--duration`` simulated seconds: the transforms of every frame, and the recording's
animation at the end. Then packs the same commands with the viewer's encoder
(``avoidman.viz.meshcat.encoder``), with ``msgpack.packb`` (the C extension; the lowered
dictionaries built as meshcat's ``lower()`` does) and with ``umsgpack.packb`` (meshcat's own),
checks the bytes are the same, and prints the best of ``--repeat`` timings side by side.
"""

from __future__ import annotations

import argparse
import time
import warnings

import msgpack
import numpy as np
import umsgpack
from meshcat.commands import SetAnimation

from avoidman.cli.simulate import controller_hints, make_controller, run_scenario, scenario_viewer
from avoidman.scenario import load_scenario
from avoidman.viz.meshcat import encoder


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    scenario = load_scenario("planar_steps")
    controller = make_controller("multiple", controller_hints(scenario))
    viewer = scenario_viewer(scenario, live=False)
    viewer.max_rate, viewer._interval = None, 0.0  # every frame drawn, as paced at real time
    viewer.start_recording(fps=30)
    stream = []
    send = viewer._conn.send_transforms

    def spy(paths, matrices):
        stream.append((list(paths), np.array(matrices)))
        send(paths, matrices)

    viewer._conn.send_transforms = spy
    options = argparse.Namespace(duration=args.duration, seed=0, quiet=True)
    run_scenario(scenario, controller, options, viewer)
    command = SetAnimation(viewer.recording.array_animation())
    lists = SetAnimation(viewer.recording.animation())
    count = sum(len(p) for p, _ in stream)

    def columns(m):
        return m.transpose(0, 2, 1).reshape(len(m), 16).tolist()

    def ours():
        for paths, m in stream:
            encoder.pack_transforms(paths, m)

    def c_extension():
        for paths, m in stream:
            for path, c in zip(paths, columns(m), strict=True):
                msgpack.packb({"type": "set_transform", "path": path, "matrix": c})

    def pure():
        for paths, m in stream:
            for path, c in zip(paths, columns(m), strict=True):
                umsgpack.packb({"type": "set_transform", "path": path, "matrix": c})

    paths, m = stream[len(stream) // 2]
    same = encoder.pack_transforms(paths, m) == [
        msgpack.packb({"type": "set_transform", "path": p, "matrix": c})
        for p, c in zip(paths, columns(m), strict=True)
    ]
    packed = encoder.pack_set_animation(command)
    same_animation = packed == msgpack.packb(lists.lower())
    print(f"stream: {len(stream)} frames, {count} transforms; animation {len(packed) / 1e6:.2f} MB")
    print(f"same bytes: transforms {same}, animation {same_animation}")
    print(f"{'transforms':<28} {'total ms':>9} {'us each':>8} {'ratio':>6}")
    base = best(ours, args.repeat)
    for name, fn in (
        ("viewer encoder (numpy)", ours),
        ("msgpack C", c_extension),
        ("umsgpack", pure),
    ):
        t = base if fn is ours else best(fn, args.repeat)
        print(f"{name:<28} {t * 1e3:>9.1f} {t / count * 1e6:>8.2f} {t / base:>6.1f}")
    ours_t = best(lambda: encoder.pack_set_animation(command), args.repeat)
    c_t = best(lambda: msgpack.packb(lists.lower()), args.repeat)
    lower_t = best(lambda: lists.lower(), args.repeat)
    print(f"{'animation':<28} {'s':>9}")
    print(f"{'viewer encoder (numpy)':<28} {ours_t:>9.3f}")
    print(f"{'lower() + msgpack C':<28} {c_t:>9.3f}   (lower() alone {lower_t:.3f})")


if __name__ == "__main__":
    main()
