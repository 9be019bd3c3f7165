"""Contact sheets: camera frames in a grid, each with a caption under it -- for a person to look at
what a dataset holds (``behavenav datagen --show``) or what a model got wrong (``behavenav eval
perception --png-dir``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from agent.errors import BehavenavError
from sim.png import save_png

SCALE = 2           # frames are drawn this many times their size (160x120 is small on a screen)


def tile(image: np.ndarray, text: str, box=None, scale: int = SCALE, text_lines: int = 3):
    """One frame (gray or RGB array) enlarged, with ``box`` (x0, y0, x1, y1 in image pixels) in red and
    ``text`` (up to ``text_lines`` lines) under it, as a PIL image."""
    from PIL import Image, ImageDraw, ImageFont
    img = Image.fromarray(np.asarray(image)).convert("RGB")
    img = img.resize((img.width * scale, img.height * scale), Image.NEAREST)
    t = Image.new("RGB", (img.width, img.height + 6 + 16 * text_lines), "white")
    t.paste(img, (0, 0))
    d = ImageDraw.Draw(t)
    if box is not None:
        x0, y0, x1, y1 = (int(v) * scale for v in box)
        d.rectangle([x0, y0, x1 - 1, y1 - 1], outline=(255, 0, 0), width=2)
    d.multiline_text((4, img.height + 3), text, fill=(0, 0, 0), font=ImageFont.load_default(), spacing=4)
    return t


def save_sheet(tiles: list, path: str | Path, columns: int) -> Path:
    """Tiles (same size) in a grid of ``columns`` on a gray ground, written as a PNG at ``path``."""
    from PIL import Image
    if not tiles:
        raise BehavenavError(f"nothing to draw into {path}")
    tw, th = tiles[0].size
    cols = min(columns, len(tiles))
    sheet = Image.new("RGB", (cols * (tw + 4) + 4, -(-len(tiles) // cols) * (th + 4) + 4), (200, 200, 200))
    for k, t in enumerate(tiles):
        sheet.paste(t, (4 + (k % cols) * (tw + 4), 4 + (k // cols) * (th + 4)))
    return save_png(sheet, path)
