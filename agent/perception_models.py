"""The perception networks: the place-type classifier ``pd`` and the landmark embedding ``lmpd``.

* :class:`PlaceNet` (``pd``, paper §III-B "perceptual behaviors"): a small CNN that maps the camera
  image (gray by default; RGB and a downsampled input are ``arch`` options) to office / corridor / hall logits.
  Its last layers keep the coarse spatial layout (a flattened 8x10 map at full resolution, not a global pool): how far the
  walls are on either side is most of what tells a 2 m corridor from a 3 m office or an 8 m hall.
* :class:`LandmarkNet` (``lmpd``, paper Eq. "MemNw"): a fully convolutional backbone trained from
  scratch (the paper used pretrained VGG pool5 cells; nothing can be downloaded here) that turns a
  120x160 RGB image into an 8x10 grid of region descriptors; two trainable linear maps, ``key`` (the
  paper's F) for memory keys and ``query`` (W) for image regions, so that their cosine is a trainable
  bilinear form of two descriptors; and the scoring of the paper::

      alpha_i = scale * sum_l mean_j cos(W(Im_l), F(LM_ij))          (l: regions, j: memory slots of place i)
      p(PL_i) = exp(alpha_i) / (sum_k exp(alpha_k) + exp(alpha_unk))

  ``alpha_unk`` is one trained constant (the unknown-place score, a threshold on accepting a
  detection).  Training uses the softmax (:meth:`LandmarkNet.logits` + cross-entropy); at run time
  :func:`hard_max` picks the place with the highest score, or none when ``alpha_unk`` is higher.
  Deviations from the paper, on purpose: slots are *averaged* per place instead of summed, so that a
  place written from more views does not score higher just for that (with m views per place, as in the
  paper, the two differ by the constant m, which ``scale`` absorbs); and with ``pool="weighted"`` or
  ``"mean"`` each region's cosine is weighted by sigmoid(objectness), so the ~78 regions of wall and
  floor around a picture add ~0 instead of noise (``pool="sum"`` is the paper's plain sum: with a
  backbone trained from scratch the background cosines drown the picture's; in our first runs it
  stalled at ~5% validation accuracy, and a control with the box's region alone learned in 30 steps).
  ``pool="mean"`` (the default) divides that weighted sum by the sum of the weights (plus MEAN_EPS):
  with a sum, a picture's score grows with the regions it covers, so no one threshold suits a far
  picture in one region and a near one in twenty; the far one could not beat the unknown score at all.
  Same data, 8 epochs, validation (held-out designs): weighted sum 78.2%, mean 88.7%; on views along
  the picture's wall (what a cf passing a door sees) 62.3% and 78.3%.  Two dilated ``context`` layers
  on the region grid (see :class:`LandmarkNet`) add to that: 88.6% and 81.9%.
  A 1x1 ``objectness`` head (trained with the landmark boxes) says which region holds a picture, so a
  memory can be written from views without boxes.  A key is not one region's descriptor (the paper
  takes "the image region that most overlaps the landmark") but the objectness-weighted mean of the
  descriptors of the picture's regions around it (:func:`picture_blob`, :func:`pooled_descriptor`):
  one region sees a near picture only in part.

Images enter as float tensors of raw 0..255 values; each net normalises with its own ``mean``/``std``
buffers (estimated over the training set, as in the paper), stored with the weights.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from agent.vocabulary import PLACE_TYPES
from sim.robot import FOV_DEG, IMAGE_HEIGHT, IMAGE_WIDTH  # FOV_DEG: for the explorer, which imports nothing from sim

#: The landmark net's region grid on a full IMAGE_HEIGHT x IMAGE_WIDTH image (four stride-2 stages).
STRIDE = 16


def grid_shape(height: int = IMAGE_HEIGHT, width: int = IMAGE_WIDTH) -> tuple[int, int]:
    """Rows and columns of the region grid that :class:`LandmarkNet` gives for an image of this size."""
    h, w = height, width
    for _ in range(4):
        h, w = (h + 1) // 2, (w + 1) // 2
    return h, w


def _cbr(cin: int, cout: int, k: int, stride: int) -> list[nn.Module]:
    return [nn.Conv2d(cin, cout, k, stride, k // 2, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)]


def _cbr_dilated(c: int, dilation: int) -> list[nn.Module]:
    return [nn.Conv2d(c, c, 3, 1, dilation, dilation=dilation, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True)]


class _Normalise(nn.Module):
    def __init__(self, channels: int) -> None:
        super().__init__()
        self.register_buffer("mean", torch.full((1, channels, 1, 1), 127.5))
        self.register_buffer("std", torch.full((1, channels, 1, 1), 64.0))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    def set_stats(self, mean, std) -> None:
        c = self.mean.shape[1]
        self.mean.copy_(torch.as_tensor(mean, dtype=torch.float32).reshape(1, c, 1, 1))
        self.std.copy_(torch.as_tensor(std, dtype=torch.float32).clamp_min(1.0).reshape(1, c, 1, 1))


# ------------------------------------------------------------------------------------------ pd
#: full camera resolution: the floor's and ceiling's tiles, of one metric size everywhere, shrink with
#: distance, which tells a hall's far wall from an office's; at half resolution (the first pd) they blur
#: away (same data and recipe, validation 96.7% -> 97.3%, evaluation 96.0% -> 97.1%; 0.6 -> 1.0 ms a frame)
PD_ARCH: dict[str, Any] = {"channels": 1, "width": 16, "height_px": IMAGE_HEIGHT, "width_px": IMAGE_WIDTH,
                           "hidden": 64, "classes": list(PLACE_TYPES)}


class PlaceNet(nn.Module):
    """office / corridor / hall logits from a (B, C, height_px, width_px) image of 0..255 values."""

    def __init__(self, channels: int = 1, width: int = 16, height_px: int = 60, width_px: int = 80,
                 hidden: int = 64, classes=PLACE_TYPES) -> None:
        super().__init__()
        self.channels, self.size = int(channels), (int(height_px), int(width_px))
        self.classes = tuple(classes)
        w = int(width)
        self.norm = _Normalise(self.channels)
        self.features = nn.Sequential(*_cbr(self.channels, w, 3, 2), *_cbr(w, 2 * w, 3, 2),
                                      *_cbr(2 * w, 4 * w, 3, 2), *_cbr(4 * w, 4 * w, 3, 2))
        h, v = self.size
        for _ in range(4):
            h, v = (h + 1) // 2, (v + 1) // 2
        self.head = nn.Sequential(nn.Flatten(), nn.Dropout(0.2), nn.Linear(4 * w * h * v, int(hidden)),
                                  nn.ReLU(inplace=True), nn.Linear(int(hidden), len(self.classes)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(self.norm(x)))


# ------------------------------------------------------------------------------------------ lmpd
LMPD_ARCH: dict[str, Any] = {"width": 12, "features": 64, "embed": 64, "height_px": IMAGE_HEIGHT,
                             "width_px": IMAGE_WIDTH, "pool": "mean", "context": (2, 4)}
POOLS = ("weighted", "sum", "mean")
#: ``pool="mean"``: the weighted sum of region cosines is divided by (sum of region weights + this), a
#: weighted mean over the picture's regions; the constant keeps a frame without any picture-like region
#: (all weights ~0) near 0 instead of dividing noise by noise
MEAN_EPS = 0.25


class LandmarkNet(nn.Module):
    """Region descriptors, keys, queries, objectness and the memory scores of the paper's Eq. (MemNw)."""

    def __init__(self, width: int = 12, features: int = 64, embed: int = 64, height_px: int = IMAGE_HEIGHT,
                 width_px: int = IMAGE_WIDTH, pool: str = "weighted", context: tuple[int, ...] = ()) -> None:
        super().__init__()
        if pool not in POOLS:
            raise ValueError(f"unknown region pooling {pool!r}; accepted: {', '.join(POOLS)}")
        self.pool = pool
        w, c = int(width), int(features)
        self.size = (int(height_px), int(width_px))
        self.grid = grid_shape(*self.size)
        self.norm = _Normalise(3)
        # ``context``: dilations of extra 3x3 layers on the region grid; each widens what one region
        # sees (receptive field 63 px without them, +32*d px per layer) at no change of the grid, so a
        # picture filling half the image still has regions that see all of it, as a key region does
        ctx = [m for d in context for m in _cbr_dilated(c, int(d))]
        self.backbone = nn.Sequential(*_cbr(3, w, 3, 2), *_cbr(w, 2 * w, 3, 2), *_cbr(2 * w, 3 * w, 3, 2),
                                      *_cbr(3 * w, c, 3, 2), *_cbr(c, c, 3, 1), *ctx, nn.Conv2d(c, c, 1))
        self.objectness = nn.Conv2d(c, 1, 1)
        self.key = nn.Linear(c, int(embed), bias=False)      # the paper's F (memory keys)
        self.query = nn.Linear(c, int(embed), bias=False)    # the paper's W (image regions)
        # scale 10 and unknown score 5 at start: one picture region must match with cosine > 0.5 (if the
        # unknown score may rise and the scale fall fast, training settles in "always unknown")
        self.log_scale = nn.Parameter(torch.tensor(2.302585))
        self.unknown = nn.Parameter(torch.tensor(5.0))

    # regions ------------------------------------------------------------------------------
    def regions(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, R, C) region descriptors (R = rows*cols, row-major) and (B, R) objectness logits."""
        f = self.backbone(self.norm(x))
        obj = self.objectness(f).flatten(1)
        return f.flatten(2).transpose(1, 2), obj

    def keys(self, descriptors: torch.Tensor) -> torch.Tensor:
        """Unit-length keys F(d) of (..., C) descriptors."""
        return F.normalize(self.key(descriptors), dim=-1)

    def queries(self, descriptors: torch.Tensor, objectness: torch.Tensor | None = None) -> torch.Tensor:
        """Queries of (B, R, C) region descriptors: unit-length W(d), each times its region's weight,
        sigmoid(objectness) with ``pool="weighted"``, 1 with ``pool="sum"`` (the paper)."""
        q = F.normalize(self.query(descriptors), dim=-1)
        if self.pool in ("weighted", "mean"):
            if objectness is None:
                raise ValueError("weighted pooling needs the regions' objectness logits")
            q = q * torch.sigmoid(objectness).unsqueeze(-1)
        return q

    # scores -------------------------------------------------------------------------------
    def scores(self, queries: torch.Tensor, keys: torch.Tensor, slot_place: torch.Tensor, n_places: int) -> torch.Tensor:
        """alpha: (B, n_places) from (B, R, D) queries (:meth:`queries`) and (K, D) unit keys;
        ``slot_place`` (K,) says which place each key (memory slot) belongs to.  Cosines (times the region
        weights) are summed over regions, averaged over a place's slots, times the trained scale."""
        qsum = queries.sum(dim=1)                              # sum over regions (of weighted unit vectors)
        if self.pool == "mean":                                # |q_l| is region l's weight w_l
            qsum = qsum / (queries.norm(dim=-1).sum(dim=1, keepdim=True) + MEAN_EPS)
        cos = qsum @ keys.T                                    # (B, K): sum_l w_l cos(q_l, k)
        onehot = F.one_hot(slot_place.long(), n_places).to(cos.dtype)   # (K, P)
        per_place = (cos @ onehot) / onehot.sum(0).clamp_min(1.0)
        return per_place * self.log_scale.exp()

    def logits(self, alpha: torch.Tensor) -> torch.Tensor:
        """Training: (B, n_places + 1) logits, the last column the constant unknown-place score; their
        softmax is the paper's p(PL_i) (and p(PL_unk))."""
        return torch.cat([alpha, self.unknown.expand(alpha.shape[0], 1)], dim=1)


#: sigmoid(objectness) above which a region shows a picture (also the explorer's)
PICTURE_PROB = 0.5


def picture_blob(prob: np.ndarray, seed: int, grid: tuple[int, int]) -> np.ndarray:
    """Boolean (R,) mask of the picture at region ``seed``: the 8-connected regions around it whose
    ``prob`` (sigmoid objectness, row-major over ``grid``) is over PICTURE_PROB; just ``seed`` if it is
    below that itself.  A memory key pools the descriptors of this blob (see :func:`pooled_descriptor`)."""
    from scipy import ndimage
    rows, cols = grid
    on = (np.asarray(prob) > PICTURE_PROB).reshape(rows, cols)
    mask = np.zeros(rows * cols, bool)
    if not on.flat[seed]:
        mask[seed] = True
        return mask
    lab, _ = ndimage.label(on, structure=np.ones((3, 3), int))
    return lab.ravel() == lab.flat[seed]


def pooled_descriptor(descriptors: torch.Tensor, weights: torch.Tensor, masks: torch.Tensor) -> torch.Tensor:
    """(N, C) weighted means of (N, R, C) region descriptors over (N, R) boolean ``masks``, weighted by
    (N, R) ``weights`` (sigmoid objectness): the descriptor a memory key is made of.  One region (the
    paper: "the image region that most overlaps the landmark") sees a near picture only in part, and a
    different part from each viewpoint; the mean over all of the picture's regions is the whole picture.
    On validation views of held-out designs (the weights of session 6, trained with one-region keys):
    one region 93.8% ranked first, pooled 96.6%; views along the wall 89.8 and 93.2%."""
    w = weights * masks.to(weights.dtype)
    return (descriptors * w.unsqueeze(-1)).sum(1) / w.sum(1, keepdim=True).clamp_min(1e-6)


def hard_max(alpha: torch.Tensor, unknown: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Run time (paper: "we replace the softmax by a hard maximum"): index of the best place per row, or
    -1 where no place scores above ``unknown``; and the best score."""
    if alpha.shape[1] == 0:
        return torch.full((alpha.shape[0],), -1, dtype=torch.long), torch.full((alpha.shape[0],), float("-inf"))
    best, idx = alpha.max(dim=1)
    return torch.where(best > unknown, idx, torch.full_like(idx, -1)), best


def fuse_for_inference(module: nn.Module) -> nn.Module:
    """Fold every Conv2d+BatchNorm2d pair of the Sequentials inside ``module`` (eval mode) into one conv."""
    from torch.nn.utils.fusion import fuse_conv_bn_eval
    for name, child in list(module.named_children()):
        if isinstance(child, nn.Sequential):
            mods, out, i = list(child), [], 0
            while i < len(mods):
                if isinstance(mods[i], nn.Conv2d) and i + 1 < len(mods) and isinstance(mods[i + 1], nn.BatchNorm2d):
                    out.append(fuse_conv_bn_eval(mods[i], mods[i + 1]))
                    i += 2
                else:
                    out.append(mods[i])
                    i += 1
            setattr(module, name, nn.Sequential(*out))
        else:
            fuse_for_inference(child)
    return module


def build(model: str, arch: dict[str, Any]) -> nn.Module:
    """The network of ``model`` ("pd" or "lmpd") from its ``arch`` dict (as stored in a weight file)."""
    if model == "pd":
        return PlaceNet(**arch)
    if model == "lmpd":
        return LandmarkNet(**arch)
    raise ValueError(f"unknown perception model {model!r}")
