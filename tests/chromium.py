"""Headless-Chromium helpers for the browser tests and the screenshot script (not viewer code).

find_chromium() -> path | None
screenshot(url, png)                  # a page (live URL or file://) as a PNG
snapshot(viewer, png, html=False)     # a Viewer's current scene
color_mask(image, color) / count_color_pixels(png, color)
"""

from __future__ import annotations

import html
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.parse
from contextlib import contextmanager
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable on PATH, or None."""
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    url: str,
    path,
    *,
    size: tuple[int, int] = (1024, 768),
    budget_ms: int = 8000,
    wall_ms: int | None = None,
    browser: str | None = None,
    timeout: float = 90.0,
) -> Path:
    """Save a PNG of a page (a live viewer URL or a ``file://`` HTML export) with headless Chromium.

    Args:
        url: the page.
        path: where the PNG goes.
        size: window width and height in pixels.
        budget_ms: virtual time the page gets to load and render before the shot.
        wall_ms: instead, real milliseconds before the shot: for a page that streams, such as a
            viewer's during a run, whose virtual time never runs out. Headless Chromium shoots
            as soon as a page has loaded (``--timeout`` only cuts a longer load short), and a
            viewer's page loads before its scene arrives over the websocket; so the page is
            shown in a frame of a wrapper page whose load a local server holds back for
            ``wall_ms`` (see :func:`_held_page`).
        browser: the Chromium executable (default: :func:`find_chromium`).
        timeout: seconds before the browser is given up on.

    Raises:
        FileNotFoundError: no Chromium found.
        RuntimeError: the browser wrote no screenshot.
    """
    browser = browser or find_chromium()
    if browser is None:
        raise FileNotFoundError(
            "no Chromium found on PATH (tried " + ", ".join(CHROMIUM_NAMES) + ")"
        )
    path = Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.unlink(missing_ok=True)
    with (
        tempfile.TemporaryDirectory(prefix="avoidman-chromium-") as profile,
        _held_page(url, wall_ms) as page,
    ):
        command = [
            browser,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            *([f"--virtual-time-budget={int(budget_ms)}"] if wall_ms is None else []),
            f"--window-size={int(size[0])},{int(size[1])}",
            f"--screenshot={path}",
            page,
        ]
        started = time.monotonic()
        result = subprocess.run(
            command,
            capture_output=True,
            text=True,
            timeout=timeout + (wall_ms or 0) / 1000.0,
            check=False,
        )
    if wall_ms is not None and time.monotonic() - started < wall_ms / 1000.0:
        raise RuntimeError(
            f"chromium shot {url} after {time.monotonic() - started:.1f} s, before the "
            f"{wall_ms / 1000.0:.1f} s its page was held for"
        )
    if not path.exists():
        tail = " | ".join(result.stderr.strip().splitlines()[-3:])
        raise RuntimeError(
            f"chromium wrote no screenshot of {url} (exit {result.returncode}): {tail}"
        )
    return path


class _HoldingHandler(BaseHTTPRequestHandler):
    """``/page?url=U&ms=T``: U in a full-window frame, plus an image that ``/hold?ms=T``
    answers only after T milliseconds, so that the page's load (and the shot) waits for it."""

    def do_GET(self) -> None:  # http.server's name for it
        parsed = urllib.parse.urlsplit(self.path)
        query = urllib.parse.parse_qs(parsed.query)
        ms = int(query.get("ms", ["0"])[0])
        if parsed.path == "/page":
            frame = html.escape(query["url"][0], quote=True)
            body = (
                "<!DOCTYPE html><html><body style='margin:0;overflow:hidden'>"
                f"<iframe src='{frame}' style='border:0;width:100vw;height:100vh'></iframe>"
                f"<img src='/hold?ms={ms}' style='position:absolute;width:1px;height:1px'>"
                "</body></html>"
            ).encode()
            content_type = "text/html"
        elif parsed.path == "/hold":
            time.sleep(ms / 1000.0)
            body, content_type = _ONE_PIXEL_GIF, "image/gif"
        else:
            self.send_error(404)
            return
        self.send_response(200)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args) -> None:  # quiet
        pass


_ONE_PIXEL_GIF = bytes.fromhex(
    "47494638396101000100800000000000ffffff21f90401000000002c00000000010001000002024401003b"
)


@contextmanager
def _held_page(url: str, wall_ms: int | None):
    """The address to shoot: ``url`` itself, or (with ``wall_ms``) a wrapper page that shows it
    and finishes loading only after ``wall_ms`` real milliseconds, served on loopback."""
    if wall_ms is None:
        yield url
        return
    server = ThreadingHTTPServer(("127.0.0.1", 0), _HoldingHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        query = urllib.parse.urlencode({"url": url, "ms": int(wall_ms)})
        yield f"http://127.0.0.1:{server.server_address[1]}/page?{query}"
    finally:
        server.shutdown()
        server.server_close()


def snapshot(viewer, path, *, html: bool = False, **kwargs) -> Path:
    """Screenshot a viewer's current scene: its live URL, or (``html=True``) its HTML export.

    A live page receives the scene over a websocket, which headless Chromium's virtual time does
    not wait for: robots with heavy meshes may be caught half loaded; their HTML export is not.

    The export goes next to the PNG (same name, ``.html``). Keyword arguments go to
    :func:`screenshot`.
    """
    path = Path(path)
    if html or not viewer.flush():  # the live page must have everything drawn so far
        page = viewer.export_html(path.with_suffix(".html"))
        return screenshot(page.resolve().as_uri(), path, **kwargs)
    return screenshot(viewer.url, path, **kwargs)


def color_mask(image: np.ndarray, color: int, hue_tolerance: float = 0.035) -> np.ndarray:
    """Pixels of an RGB(A) image (h, w, 3|4) whose hue is that of ``color``, saturated and lit.

    Shading changes a surface's brightness and (with white light) its saturation, but hardly its
    hue; so a pixel counts when its hue is within ``hue_tolerance`` (a fraction of the colour
    circle) of the colour's hue, its saturation above 0.45 and its value above 0.3.
    """
    from matplotlib.colors import rgb_to_hsv

    rgb = np.asarray(image, dtype=float)[..., :3]
    if rgb.max() > 1.0:
        rgb = rgb / 255.0
    hsv = rgb_to_hsv(rgb)
    target = rgb_to_hsv(np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255]) / 255.0)
    distance = np.abs(hsv[..., 0] - target[0])
    distance = np.minimum(distance, 1.0 - distance)
    return (distance < hue_tolerance) & (hsv[..., 1] > 0.45) & (hsv[..., 2] > 0.3)


def count_color_pixels(png, color: int, hue_tolerance: float = 0.035) -> int:
    """How many pixels of a PNG file show ``color`` (see :func:`color_mask`)."""
    import matplotlib.image

    return int(color_mask(matplotlib.image.imread(str(png)), color, hue_tolerance).sum())
