"""The viewer's local copy of the meshcat scene tree, and the static HTML page made from it."""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import numpy as np
import umsgpack

with warnings.catch_warnings():  # meshcat's server module imports a deprecated pyzmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    from meshcat.servers import zmqserver
    from meshcat.servers.tree import SceneTree, find_node


class LocalScene:
    """The packed commands a meshcat server would hold, applied exactly as its server does.

    With it a static HTML page can be made with or without a server (headless from the start,
    or after the server was lost), and tests can read back what was drawn.
    """

    def __init__(self) -> None:
        self.tree = SceneTree()
        self._nodes: dict[str, object] = {}

    def store(self, kind: str, path: str, packed: bytes) -> None:
        """Apply one packed command (``set_object``, ``set_transform``, ...) to the tree."""
        if kind == "delete":
            self._nodes.clear()
            entries = [p for p in path.split("/") if p]
            if entries:
                find_node(self.tree, entries[:-1]).pop(entries[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = self._nodes.get(path)
        if node is None:
            node = self._nodes[path] = find_node(self.tree, [p for p in path.split("/") if p])
        if kind == "set_transform":
            node.transform = packed
        elif kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed

    def node(self, entries) -> SceneTree | None:
        """The node at a path given as its entries (``["meshcat", "robot"]``), or None."""
        node = self.tree
        for entry in entries:
            if entry not in node:
                return None
            node = node[entry]
        return node

    def transform(self, entries) -> np.ndarray | None:
        """The last transform (4, 4) of a node, or None."""
        node = self.node(entries)
        if node is None or node.transform is None:
            return None
        matrix = umsgpack.unpackb(node.transform)["matrix"]
        return np.asarray(matrix, dtype=float).reshape(4, 4).T

    def visible(self, entries) -> bool:
        """A node's own last visibility setting (True when it has none)."""
        node = self.node(entries)
        for packed in reversed(node.properties if node is not None else []):
            data = umsgpack.unpackb(packed)
            if data.get("property") == "visible":
                return bool(data["value"])
        return True

    def has_object(self, entries) -> bool:
        """Whether a node holds geometry."""
        node = self.node(entries)
        return node is not None and node.object is not None

    def html(self) -> str:
        """The self-contained page of the scene: meshcat's server's own ``get_scene`` answer.

        It embeds meshcat's viewer script and one ``fetch`` of every packed command, so it opens
        offline from disk.
        """
        reply = []
        server = SimpleNamespace(tree=self.tree, zmq_socket=SimpleNamespace(send=reply.append))
        zmqserver.ZMQWebSocketBridge.handle_zmq(server, [b"get_scene"])
        return reply[0].decode("utf-8")

    def __repr__(self) -> str:
        return f"LocalScene(nodes={len(self._nodes)})"
