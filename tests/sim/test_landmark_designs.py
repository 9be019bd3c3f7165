"""Landmark pictures: deterministic, all LANDMARK_POOL designs clearly distinct, unlike the walls."""
import numpy as np
import pytest
from PIL import Image

from agent.errors import BehavenavError
from sim.floorplan import LANDMARK_POOL, N_WALL_TEXTURES
from sim.landmark_designs import design_factors, design_image
from sim.textures import wall_texture


def _pool16() -> np.ndarray:
    return np.stack([design_image(i, 16) for i in range(LANDMARK_POOL)]).reshape(LANDMARK_POOL, -1) / 255.0


def _pairwise_min(a: np.ndarray, b: np.ndarray, same: bool) -> float:
    d = (a ** 2).sum(1)[:, None] + (b ** 2).sum(1)[None] - 2 * a @ b.T
    if same:
        np.fill_diagonal(d, np.inf)
    return float(np.sqrt(max(d.min(), 0.0)))


def test_shape_dtype_and_determinism():
    img = design_image(5)
    assert img.shape == (64, 64, 3) and img.dtype == np.uint8
    assert design_image(5, 16).shape == (16, 16, 3)
    assert np.array_equal(design_image(5), design_image(5))
    img[:] = 0                                   # callers get copies, never the cache
    assert design_image(5).any()


def test_every_design_differs_clearly_from_every_other_at_16px():
    # 2.0 in [0,1] RGB units is about ten pixels changed from one saturated colour to another
    assert _pairwise_min(_pool16(), _pool16(), same=True) > 2.0


def test_neighbouring_indices_differ_in_every_factor():
    for i in range(LANDMARK_POOL - 1):
        a, b = design_factors(i), design_factors(i + 1)
        assert all(x != y for x, y in zip(a[:3], b[:3])), (i, a, b)


def test_designs_do_not_look_like_wall_patches():
    patches = []
    for k in range(N_WALL_TEXTURES):
        tex = wall_texture(k)
        for r in range(0, 120, 20):          # picture-sized (0.6 m = 38 px) patches of each texture
            for c in range(0, 120, 20):
                patches.append(np.asarray(Image.fromarray(tex[r:r + 38, c:c + 38]).resize((16, 16), Image.BOX)))
    walls = np.stack(patches).reshape(len(patches), -1) / 255.0
    assert _pairwise_min(_pool16(), walls, same=False) > 5.0


@pytest.mark.parametrize("design", [-1, LANDMARK_POOL, 2.0, "3", True])
def test_bad_design_index(design):
    with pytest.raises(BehavenavError, match="landmark design"):
        design_image(design)


@pytest.mark.parametrize("px", [4, 0, 16.0, "64", True])
def test_bad_picture_size(px):
    with pytest.raises(BehavenavError, match="px"):
        design_image(3, px)
