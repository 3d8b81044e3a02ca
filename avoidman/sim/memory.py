"""What the camera has shown of the standing objects, kept after they leave its view."""

from __future__ import annotations


class SceneMemory:
    r"""The standing objects the camera has seen, remembered at the pose it saw them in.

    A camera that moves with the EE (:class:`~avoidman.sim.fov.PathFieldOfView`) looks at the
    coming stretch of path, so a standing object the EE has passed leaves its view while the
    links behind the EE may still swing towards it. With a memory, the camera window at t holds

    .. math::

        O_{window}(t) = V(t) \;\cup\; \{\, O : O \text{ standing when seen at some } t' < t \,\}

    with V(t) the objects in view at t (docs/theory.md §9): an object enters the memory when it
    is seen standing still (twist zero) and stays, at that pose, from then on. Moving objects
    are not remembered: their pose once out of view is not known. Nothing unseen is ever added.

    The loop keeps one memory per run (:func:`avoidman.sim.loop.simulate` makes it when the
    field of view has ``memory=True``) and hands it to every camera window.
    """

    def __init__(self) -> None:
        self._kept: dict[int, tuple[object, object]] = {}  # id(shape) -> (shape, its twist)

    def __len__(self) -> int:
        return len(self._kept)

    def update(self, objects, twists, seen) -> tuple[tuple, tuple]:
        """Remember the standing objects in view; return the window's objects and twists.

        Args:
            objects: the world's objects at t (``scene.at(t).objects``).
            twists: their twists at t, in the same order.
            seen: one bool per object: in view at t.

        Returns:
            ``(objects, twists)``: those in view at t, then the remembered ones not in view.
        """
        visible = [(o, w) for o, w, s in zip(objects, twists, seen, strict=True) if s]
        for obj, twist in visible:
            if twist.is_zero:
                self._kept.setdefault(id(obj), (obj, twist))
        shown = {id(o) for o, _ in visible}
        recalled = [(o, w) for key, (o, w) in self._kept.items() if key not in shown]
        pairs = visible + recalled
        return tuple(o for o, _ in pairs), tuple(w for _, w in pairs)
