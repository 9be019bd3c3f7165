"""Procedurally drawn landmark pictures: ``LANDMARK_POOL`` designs, each a bold shape on a plain ground.

A design is a combination of four factors, each of which changes a large share of the picture (so that
any two designs differ strongly even at 16x16 pixels, and every design reads from a few metres away at
160x120): background colour (8), foreground colour (7, never the background), shape (10) and style
(filled, or the shape with a large hole of the background colour / a contrasting centre disc).
Index -> combination goes through a fixed affine bijection so that neighbouring indices differ in every
factor.  Colours are saturated RGB-cube corners, unlike the dull, low-contrast wall textures.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from agent.errors import BehavenavError
from sim.floorplan import LANDMARK_POOL

#: saturated, mutually distant colours (RGB cube corners)
COLOURS = np.array([
    (0, 0, 0), (255, 255, 255), (220, 0, 0), (0, 180, 0),
    (0, 60, 230), (255, 220, 0), (230, 0, 200), (0, 210, 230),
], dtype=np.float32)
SHAPES = ("circle", "diamond", "triangle_up", "triangle_down", "plus", "x_cross",
          "h_bars", "v_bars", "star", "checker")
STYLES = 2
N_COMBOS = len(COLOURS) * (len(COLOURS) - 1) * len(SHAPES) * STYLES   # 1120
_MULT, _ADD = 617, 131   # gcd(617, N_COMBOS) == 1, so index -> combo is a bijection
assert N_COMBOS >= LANDMARK_POOL

_SUPER_PX = 128   # shapes are drawn at least this large, then area-averaged down (anti-aliased)


def design_factors(design: int) -> tuple[int, int, str, int]:
    """(background colour, foreground colour, shape, style) of ``design``."""
    _check_design(design)
    combo = (design * _MULT + _ADD) % N_COMBOS
    combo, style = divmod(combo, STYLES)
    combo, shape = divmod(combo, len(SHAPES))
    bg, fg = divmod(combo, len(COLOURS) - 1)
    fg = fg if fg < bg else fg + 1
    return bg, fg, SHAPES[shape], style


def design_image(design: int, px: int = 64) -> np.ndarray:
    """The picture of ``design`` as a (px, px, 3) uint8 array; deterministic per index."""
    _check_design(design)
    if not isinstance(px, int) or isinstance(px, bool) or px < 8 or px > 1024:
        raise BehavenavError(f"picture size px must be a whole number from 8 to 1024, got {px!r}")
    return _draw(design, px).copy()


@lru_cache(maxsize=4096)
def _draw(design: int, px: int) -> np.ndarray:
    bg, fg, shape, style = design_factors(design)
    sup = -(-_SUPER_PX // px)
    n = px * sup
    c = (np.arange(n) + 0.5) / n * 2 - 1          # pixel centres in [-1, 1]
    x, y = np.meshgrid(c, -c)                     # y up, like a drawing
    mask = _shape_mask(shape, x, y)
    img = np.empty((n, n, 3), np.float32)
    img[:] = COLOURS[bg]
    img[mask] = COLOURS[fg]
    if style == 1:
        # a big centre disc in a third colour: changes the middle third of the picture
        third = (bg + fg + 3) % len(COLOURS)
        while third in (bg, fg):
            third = (third + 1) % len(COLOURS)
        img[x ** 2 + y ** 2 < 0.33 ** 2] = COLOURS[third]
    small = img.reshape(px, sup, px, sup, 3).mean(axis=(1, 3))
    out = np.clip(np.rint(small), 0, 255).astype(np.uint8)
    out.setflags(write=False)
    return out


def _shape_mask(shape: str, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Boolean mask of a bold shape filling most of the [-1, 1]^2 square."""
    ax, ay = np.abs(x), np.abs(y)
    if shape == "circle":
        return x ** 2 + y ** 2 < 0.8 ** 2
    if shape == "diamond":
        return ax + ay < 0.9
    if shape == "triangle_up":
        return (y > -0.75) & (y < 0.85 - 1.8 * ax)
    if shape == "triangle_down":
        return (y < 0.75) & (y > -0.85 + 1.8 * ax)
    if shape == "plus":
        return ((ax < 0.28) & (ay < 0.85)) | ((ay < 0.28) & (ax < 0.85))
    if shape == "x_cross":
        return (np.abs(x - y) < 0.4) & (np.abs(x + y) < 1.6) | (np.abs(x + y) < 0.4) & (np.abs(x - y) < 1.6)
    if shape == "h_bars":
        return (ax < 0.85) & (np.floor((y + 1) * 2.5).astype(int) % 2 == 1)
    if shape == "v_bars":
        return (ay < 0.85) & (np.floor((x + 1) * 2.5).astype(int) % 2 == 1)
    if shape == "star":
        r = np.hypot(x, y)
        a = np.arctan2(x, y)                       # 0 at the top: a star standing on two points
        k = np.cos(5 * a)
        return r < 0.42 + 0.45 * np.clip(k, 0, 1) ** 2 + 0.05
    if shape == "checker":
        return (ax < 0.85) & (ay < 0.85) & ((x > 0) ^ (y > 0))
    raise AssertionError(shape)


def _check_design(design: int) -> None:
    if not isinstance(design, (int, np.integer)) or isinstance(design, bool) or not 0 <= design < LANDMARK_POOL:
        raise BehavenavError(f"landmark design must be a whole number from 0 to {LANDMARK_POOL - 1}, got {design!r}")
