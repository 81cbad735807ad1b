"""Checks of a written figure's content, not only its existence (issue 27 item 7): a PNG's
size in pixels and the colours of the lines it should carry; a PDF's structure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb


def png_colours(path: Path, colours, min_pixels: int = 30, min_size=(300, 200)) -> np.ndarray:
    """Assert that the PNG at ``path`` is at least ``min_size`` pixels (width, height) and
    holds at least ``min_pixels`` pixels of each of ``colours`` (matplotlib colour specs, to
    0.06 per RGB channel: the anti-aliased lines' cores); returns the image."""
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))[..., :3]
    h, w = img.shape[:2]
    assert w >= min_size[0] and h >= min_size[1], (path.name, w, h)
    for c in colours:
        near = np.all(np.abs(img - np.array(to_rgb(c))) < 0.06, axis=-1)
        assert int(near.sum()) >= min_pixels, (path.name, c, int(near.sum()))
    return img


def pdf_pages(path: Path) -> int:
    """Assert that ``path`` is a complete PDF; the number of its pages."""
    data = path.read_bytes()
    assert data.startswith(b"%PDF-") and b"%%EOF" in data[-64:], path.name
    n = data.count(b"/Type /Page") - data.count(b"/Type /Pages")
    assert n >= 1, path.name
    return n
