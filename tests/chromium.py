"""Headless-Chromium helpers for the browser tests and the screenshot script (not viewer code).

find_chromium() -> path | None
screenshot(url, png)                  # a page (live URL or file://) as a PNG
snapshot(viewer, png, html=False)     # a Viewer's current scene
color_mask(image, color) / count_color_pixels(png, color)
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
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
        wall_ms: instead, real milliseconds before the shot (``--timeout``): for a page that
            streams, such as a viewer's during a run, whose virtual time never runs out.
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
    with tempfile.TemporaryDirectory(prefix="avoidman-chromium-") as profile:
        command = [
            browser,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--virtual-time-budget={int(budget_ms)}"
            if wall_ms is None
            else f"--timeout={int(wall_ms)}",
            f"--window-size={int(size[0])},{int(size[1])}",
            f"--screenshot={path}",
            url,
        ]
        result = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout, check=False
        )
    if not path.exists():
        tail = " | ".join(result.stderr.strip().splitlines()[-3:])
        raise RuntimeError(
            f"chromium wrote no screenshot of {url} (exit {result.returncode}): {tail}"
        )
    return path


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
