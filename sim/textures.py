"""Procedural wall, floor and ceiling textures, and the on-disk cache that pybullet's loadTexture needs.

Walls use only ``N_WALL_TEXTURES`` textures on purpose (repeated appearance is part of the problem the
paper studies).  All textures are dull and low-contrast so that the saturated landmark pictures stand out;
all tile seamlessly (periodic noise, whole numbers of bricks/planks/tiles per tile) because the world maps
them with repeating UV coordinates.  A wall texture spans ``WALL_TEXTURE_METRES`` horizontally and the full
wall height vertically; image row 0 is the top of the wall.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np
from PIL import Image

from sim.floorplan import N_WALL_TEXTURES

TEXTURE_PX = 160            # square wall textures: 64 px per metre on a 2.5 m wall
WALL_TEXTURE_METRES = 2.5   # horizontal span of one wall texture tile (m)
FLOOR_TEXTURE_METRES = 2.0
CEILING_TEXTURE_METRES = 2.4
WALL_TEXTURE_NAMES = ("plaster", "brick", "wood panels", "tiles", "painted dado")
assert len(WALL_TEXTURE_NAMES) == N_WALL_TEXTURES


def _periodic_noise(rng: np.random.Generator, n: int, max_freq: int = 6) -> np.ndarray:
    """Smooth noise in [-1, 1] that tiles seamlessly (a sum of integer-frequency sinusoids)."""
    t = np.arange(n) / n * 2 * np.pi
    u, v = np.meshgrid(t, t)
    out = np.zeros((n, n))
    for _ in range(24):
        fu, fv = rng.integers(0, max_freq + 1, size=2)
        out += np.cos(fu * u + fv * v + rng.uniform(0, 2 * np.pi)) / (1 + fu + fv)
    return out / np.abs(out).max()


def _skirting(img: np.ndarray, colour=(70, 60, 55), height_px: int = 6) -> np.ndarray:
    """A dark skirting board at the foot of every wall: it marks where wall meets floor."""
    img[-height_px:] = colour
    img[-height_px] = (45, 40, 38)
    return img


@lru_cache(maxsize=None)
def wall_texture(index: int) -> np.ndarray:
    """Wall texture ``index`` (0 .. N_WALL_TEXTURES-1) as (TEXTURE_PX, TEXTURE_PX, 3) uint8."""
    if not isinstance(index, int) or not 0 <= index < N_WALL_TEXTURES:
        raise ValueError(f"wall texture index must be 0..{N_WALL_TEXTURES - 1}, got {index!r}")
    n = TEXTURE_PX
    rng = np.random.default_rng(1000 + index)
    noise = _periodic_noise(rng, n)[..., None]
    fine = rng.normal(0, 1, (n, n, 1))
    rows, cols = np.mgrid[0:n, 0:n]
    if index == 0:       # plaster: warm off-white, mottled
        img = np.array([222, 212, 192]) + 10 * noise + 3 * fine
    elif index == 1:     # brick: 5 bricks per tile across, 10 courses, half-brick bond
        course = rows // 16
        shift = (course % 2) * 16
        mortar = (rows % 16 < 2) | ((cols + shift) % 32 < 2)
        brick_id = course * 7 + (cols + shift) // 32
        tone = np.random.default_rng(7).uniform(-14, 14, brick_id.max() + 1)[brick_id][..., None]
        img = np.where(mortar[..., None], np.array([175, 168, 158]), np.array([150, 82, 62]) + tone)
        img = img + 6 * noise + 4 * fine
    elif index == 2:     # wood panels: 10 vertical planks with grooves and grain
        plank = cols // 16
        tone = np.random.default_rng(8).uniform(-12, 12, 10)[plank][..., None]
        grain = np.sin(cols / 1.7 + 3 * noise[..., 0])[..., None]
        img = np.array([150, 108, 70]) + tone + 8 * grain + 3 * fine
        img[cols % 16 == 0] = (85, 58, 38)
    elif index == 3:     # tiles: pale blue-grey squares (8 per tile), white grout
        grout = (rows % 20 < 2) | (cols % 20 < 2)
        img = np.where(grout[..., None], np.array([235, 235, 230]), np.array([168, 186, 196]) + 5 * noise)
        img = img + 2 * fine
    else:                # painted wall: pale green above a darker dado rail at about 1 m
        dado = rows > n - 64
        img = np.where(dado[..., None], np.array([96, 128, 104]), np.array([196, 214, 190])) + 6 * noise + 2 * fine
        img[(rows >= n - 66) & (rows <= n - 63)] = (235, 232, 220)
    img = _skirting(np.asarray(img, dtype=np.float64))
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


@lru_cache(maxsize=None)
def floor_texture() -> np.ndarray:
    """Grey carpet tiles, 0.5 m square (4 per tile), alternating pile direction."""
    n = 128
    rng = np.random.default_rng(2000)
    rows, cols = np.mgrid[0:n, 0:n]
    checker = ((rows // 32 + cols // 32) % 2)[..., None]
    img = np.array([112, 112, 118]) + 9 * checker + 6 * _periodic_noise(rng, n)[..., None] + 5 * rng.normal(0, 1, (n, n, 1))
    img[(rows % 32 == 0) | (cols % 32 == 0)] = (92, 92, 98)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


@lru_cache(maxsize=None)
def ceiling_texture() -> np.ndarray:
    """Suspended-ceiling panels, 0.6 m square (4 per tile), light grey grid."""
    n = 96
    rows, cols = np.mgrid[0:n, 0:n]
    img = np.full((n, n, 3), 232.0)
    img[(rows % 24 < 1) | (cols % 24 < 1)] = (190, 190, 190)
    return img.astype(np.uint8)


def cache_dir() -> Path:
    """Where texture files live: $BEHAVENAV_CACHE, else $XDG_CACHE_HOME/behavenav or ~/.cache/behavenav,
    else a per-user temp folder when the home folder is not writable."""
    candidates = []
    if os.environ.get("BEHAVENAV_CACHE"):
        candidates.append(Path(os.environ["BEHAVENAV_CACHE"]))
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    candidates.append(Path(base) / "behavenav")
    candidates.append(Path(tempfile.gettempdir()) / f"behavenav-{os.getuid() if hasattr(os, 'getuid') else 'user'}")
    for d in candidates:
        try:
            (d / "textures").mkdir(parents=True, exist_ok=True)
            if os.access(d / "textures", os.W_OK):
                return d / "textures"
        except OSError:
            continue
    raise OSError("no writable cache folder for textures (set BEHAVENAV_CACHE)")


def texture_file(name: str, image: np.ndarray) -> Path:
    """A PNG of ``image`` in the cache, named by its content hash: written once, safe under concurrency
    (write to a temporary name, then atomically rename)."""
    image = np.ascontiguousarray(image, dtype=np.uint8)
    digest = hashlib.sha1(image.tobytes() + str(image.shape).encode()).hexdigest()[:16]
    path = cache_dir() / f"{name}-{digest}.png"
    if not path.exists():
        fd, tmp = tempfile.mkstemp(suffix=".png", dir=path.parent)
        os.close(fd)
        try:
            Image.fromarray(image).save(tmp)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return path
