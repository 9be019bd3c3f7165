"""Perceptual behaviors at run time: where is the robot?

* :class:`PlaceDetector` (``pd``): office, corridor or hall, from the camera image.
* :class:`LandmarkDetector` + :class:`LandmarkMemory` (``lmpd``, paper §III-B "memory-based behaviors"):
  a memory is **written per building** (``memory.write(place, images)``, from a few views of the
  picture that marks each place, e.g. rendered by a guided tour or gathered while exploring), then
  ``memory.detect(image)`` says which of its places the image shows, or ``None`` (the paper's hard max
  over the place scores and the constant unknown-place score).  A memory is saved as an ``.npz`` next
  to the building's graph and loaded back with the same lmpd weights (a fingerprint checks that).

Both take camera images as the World gives them: (120, 160, 3) uint8 RGB, or (120, 160) uint8 gray
for ``pd`` (the landmark memory needs colour).  Networks are loaded from the shipped weight files
(``agent/weights/pd.pt``, ``lmpd.pt``) unless a path is given; Conv+BatchNorm pairs are folded for
speed.  Inference is single images or batches, no gradient.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Iterable, NamedTuple, Sequence

import numpy as np

from agent.errors import BehavenavError
from agent.vocabulary import PLACE_TYPES
from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH

MEMORY_FORMAT = "behavenav-landmark-memory-1"


# ------------------------------------------------------------------------------------------ inputs
def _images(images, rgb_required: bool, what: str) -> np.ndarray:
    a = np.asarray(images)
    if a.dtype != np.uint8:
        raise BehavenavError(f"{what}: camera images must be uint8, got {a.dtype}")
    if a.ndim in (2, 3) and a.shape[:2] == (IMAGE_HEIGHT, IMAGE_WIDTH):
        a = a[None]
    ok_rgb = a.ndim == 4 and a.shape[1:] == (IMAGE_HEIGHT, IMAGE_WIDTH, 3)
    ok_gray = a.ndim == 3 and a.shape[1:] == (IMAGE_HEIGHT, IMAGE_WIDTH)
    if not (ok_rgb or (ok_gray and not rgb_required)):
        want = f"({IMAGE_HEIGHT}, {IMAGE_WIDTH}, 3) RGB" + ("" if rgb_required else f" or ({IMAGE_HEIGHT}, {IMAGE_WIDTH}) gray")
        raise BehavenavError(f"{what}: expected {want} camera images (or a batch of them), got shape {a.shape}")
    return a


def downsample_place_input(images: np.ndarray, channels: int = 1, size: tuple[int, int] | None = None) -> np.ndarray:
    """(N, C, *size) float32 pd input from (N, 120, 160, 3) RGB or (N, 120, 160) gray uint8: gray as
    World.camera_gray computes it (OpenCV's ITU-R 601 luma), then area averaging down to ``size`` (the
    net's ``height_px, width_px``, a whole fraction of the camera image; default: PD_ARCH's)."""
    if size is None:
        from agent.perception_models import PD_ARCH
        size = (PD_ARCH["height_px"], PD_ARCH["width_px"])
    a = _images(images, rgb_required=channels == 3, what="place detector")
    if channels == 1 and a.ndim == 4:
        import cv2
        a = np.stack([cv2.cvtColor(im, cv2.COLOR_RGB2GRAY) for im in a])
    x = a.astype(np.float32)
    x = x[:, :, :, None] if x.ndim == 3 else x
    n, h, w, c = x.shape
    f = h // int(size[0])
    if f < 1 or h != f * int(size[0]) or w != f * int(size[1]):
        raise BehavenavError(f"place detector: a {h}x{w} image cannot be reduced to the net's input "
                             f"{size[0]}x{size[1]} (a whole fraction of it is needed)")
    if f > 1:
        x = x.reshape(n, h // f, f, w // f, f, c).mean(axis=(2, 4))
    return np.ascontiguousarray(x.transpose(0, 3, 1, 2))


def _load_net(model: str, weights):
    import torch
    from agent.perception_models import build, fuse_for_inference
    from agent.weights import load_state, load_weights, shipped
    path = Path(weights) if weights is not None else shipped(model)
    ckpt = load_weights(path, model)
    try:
        net = build(model, dict(ckpt["arch"]))
    except (TypeError, ValueError, KeyError) as exc:
        raise BehavenavError(f"weight file {path} has an architecture this code cannot build: {exc}") from None
    load_state(net, ckpt, path)
    net.eval()
    fingerprint = hashlib.sha256(b"".join(v.numpy().tobytes() for _, v in sorted(ckpt["state"].items()))).hexdigest()[:16]
    with torch.no_grad():
        fuse_for_inference(net)
    return net, path, ckpt, fingerprint


# ------------------------------------------------------------------------------------------ pd
class PlaceDetector:
    """Place type (office / corridor / hall) from a camera image, with the trained ``pd`` network."""

    def __init__(self, weights: str | Path | None = None) -> None:
        self.net, self.path, ckpt, _ = _load_net("pd", weights)
        self.classes: tuple[str, ...] = tuple(self.net.classes)
        self.meta = ckpt.get("meta", {})

    def _logits(self, images) -> np.ndarray:
        import torch
        x = downsample_place_input(images, self.net.channels, self.net.size)
        with torch.inference_mode():
            return self.net(torch.from_numpy(x)).numpy()

    def probabilities(self, image) -> dict[str, float]:
        """Softmax probability of each place type for one image."""
        z = self._logits(image)[0]
        e = np.exp(z - z.max())
        return {c: float(v) for c, v in zip(self.classes, e / e.sum())}

    def predict(self, image) -> str:
        """The most probable place type of one image."""
        return self.classes[int(self._logits(image)[0].argmax())]

    def predict_batch(self, images, batch: int = 256) -> np.ndarray:
        """Indices into ``classes`` (PLACE_TYPES) for a batch of images."""
        a = np.asarray(images)
        out = [self._logits(a[i:i + batch]).argmax(1) for i in range(0, len(a), batch)]
        return np.concatenate(out) if out else np.zeros(0, int)


# ------------------------------------------------------------------------------------------ lmpd
class Detection(NamedTuple):
    """What :meth:`LandmarkMemory.detect` saw: a place of the memory, or None; and the best place score
    (the paper's alpha; a place is reported when it exceeds ``LandmarkDetector.unknown_score``)."""
    place: str | None
    score: float


class LandmarkDetector:
    """The trained ``lmpd`` network: region keys and queries of camera images."""

    def __init__(self, weights: str | Path | None = None) -> None:
        net, self.path, ckpt, self.fingerprint = _load_net("lmpd", weights)
        self._set(net)
        self.meta = ckpt.get("meta", {})

    @classmethod
    def from_net(cls, net, fingerprint: str = "untracked") -> "LandmarkDetector":
        """Wrap a (training-time) LandmarkNet without a weight file (validation, tests)."""
        self = cls.__new__(cls)
        self.path, self.meta, self.fingerprint = None, {}, fingerprint
        self._set(net)
        return self

    def _set(self, net) -> None:
        self.net = net
        self.unknown_score = float(net.unknown.detach())

    def _regions(self, images, batch: int = 128):
        import torch
        a = _images(images, rgb_required=True, what="landmark detector")
        was = self.net.training
        self.net.eval()
        descs, objs = [], []
        with torch.inference_mode():
            for i in range(0, len(a), batch):
                d, o = self.net.regions(torch.from_numpy(a[i:i + batch]).permute(0, 3, 1, 2).float())
                descs.append(d)
                objs.append(o)
        self.net.train(was)
        return torch.cat(descs), torch.cat(objs)

    def keys(self, images, boxes=None) -> np.ndarray:
        """(N, D) memory keys of N views of one picture, each pooled over the picture's regions
        (:func:`agent.perception_models.picture_blob`) around the region that most overlaps its box
        (x0, y0, x1, y1) when ``boxes`` are given, else around the region the objectness head finds
        most picture-like."""
        import torch
        from agent.perception_models import picture_blob, pooled_descriptor
        desc, obj = self._regions(images)
        if boxes is not None:
            from agent.train_perception import region_targets
            boxes = np.asarray(boxes, dtype=np.int64).reshape(-1, 4)
            if len(boxes) != len(desc):
                raise BehavenavError(f"write: {len(desc)} images but {len(boxes)} boxes")
            _, best = region_targets(boxes, self.net.grid)
            if (best < 0).any():
                raise BehavenavError("write: a box lies outside the image")
            pick = best
        else:
            pick = obj.argmax(1).numpy()
        prob = torch.sigmoid(obj)
        masks = torch.from_numpy(np.stack([picture_blob(p, int(k), self.net.grid) for p, k in zip(prob.numpy(), pick)]))
        with torch.inference_mode():
            return self.net.keys(pooled_descriptor(desc, prob, masks)).numpy()

    def queries(self, images) -> "object":
        """(N, R, D) queries of the R regions of N images (torch tensor; unit length times the region's
        weight, see :meth:`LandmarkNet.queries`)."""
        import torch
        desc, obj = self._regions(images)
        with torch.inference_mode():
            return self.net.queries(desc, obj)


class LandmarkMemory:
    """The key-value memory of one building: keys of each place's picture, values the place ids."""

    def __init__(self, detector: LandmarkDetector | None = None) -> None:
        self.detector = detector if detector is not None else LandmarkDetector()
        self.places: list[str] = []            # distinct places, in writing order
        self._keys = np.zeros((0, 0), np.float32)
        self._slot_place = np.zeros(0, np.int64)

    def __len__(self) -> int:
        return len(self.places)

    @property
    def slots(self) -> int:
        return int(len(self._slot_place))

    def write(self, place: str, images, boxes=None) -> None:
        """Add views of the picture that marks ``place`` (one or a batch of RGB camera images, each
        showing that picture; optional boxes locate it).  Writing a place again adds slots to it."""
        if not isinstance(place, str) or not place:
            raise BehavenavError(f"write: place must be a non-empty string, got {place!r}")
        self.add_keys(place, self.detector.keys(images, boxes))

    def keys_of(self, place: str) -> np.ndarray:
        """(slots, dim) keys written for ``place`` (a copy), e.g. to give them to another memory."""
        if place not in self.places:
            raise BehavenavError(f"keys_of: {place!r} is not in this memory (it has {len(self.places)} places)")
        return self._keys[self._slot_place == self.places.index(place)].copy()

    def add_keys(self, place: str, keys: np.ndarray) -> None:
        """Add slots for ``place`` from keys made by this memory's detector (:meth:`keys_of`, or
        :meth:`LandmarkDetector.keys`): a memory under other names without rendering views again."""
        if not isinstance(place, str) or not place:
            raise BehavenavError(f"add_keys: place must be a non-empty string, got {place!r}")
        keys = np.asarray(keys, np.float32)
        if keys.ndim != 2 or (self._keys.size and keys.shape[1] != self._keys.shape[1]):
            want = self._keys.shape[1] if self._keys.size else "D"
            raise BehavenavError(f"add_keys: keys for {place!r} must be (slots, {want}), got {keys.shape}")
        if place not in self.places:
            self.places.append(place)
        pid = self.places.index(place)
        self._keys = keys if self._keys.size == 0 else np.concatenate([self._keys, keys])
        self._slot_place = np.concatenate([self._slot_place, np.full(len(keys), pid, np.int64)])

    def keys_cosine(self, keys: np.ndarray, place: str) -> float:
        """How far ``keys`` agree with ``place``'s: the mean cosine over all pairs of them and its slots
        (keys are unit vectors, LandmarkNet.keys), e.g. to tell one picture written twice."""
        return float((np.asarray(keys, np.float32) @ self.keys_of(place).T).mean())

    def merge(self, keep: str, drop: str) -> None:
        """Make ``drop``'s slots ``keep``'s and forget the name ``drop`` (one picture written twice)."""
        for place in (keep, drop):
            if place not in self.places:
                raise BehavenavError(f"merge: {place!r} is not in this memory (it has {len(self.places)} places)")
        if keep == drop:
            return
        k, d = self.places.index(keep), self.places.index(drop)
        slots = self._slot_place.copy()
        slots[slots == d] = k
        slots[slots > d] -= 1
        self._slot_place = slots
        self.places.pop(d)

    def scores_batch(self, images) -> np.ndarray:
        """(N, places) alpha scores of the paper's equation for N images."""
        import torch
        q = self.detector.queries(images)
        if not self.places:
            return np.zeros((q.shape[0], 0), np.float32)
        with torch.inference_mode():
            return self.detector.net.scores(q, torch.from_numpy(self._keys), torch.from_numpy(self._slot_place),
                                            len(self.places)).numpy()

    def scores(self, image) -> dict[str, float]:
        """Score of every place for one image, plus ``"<unknown>"`` (the constant unknown score)."""
        s = self.scores_batch(image)[0]
        return {**{p: float(v) for p, v in zip(self.places, s)}, "<unknown>": self.detector.unknown_score}

    def detect_batch(self, images) -> list[Detection]:
        """Hard max per image: the best place if its score beats the unknown score, else None."""
        import torch
        from agent.perception_models import hard_max
        s = torch.from_numpy(self.scores_batch(images))
        idx, best = hard_max(s, self.detector.unknown_score)
        return [Detection(self.places[i] if i >= 0 else None, float(b)) for i, b in zip(idx.tolist(), best.tolist())]

    def detect(self, image) -> Detection:
        """Which place of this memory ``image`` shows (``Detection(place, score)``; place None: none)."""
        return self.detect_batch(image)[0]

    # ---------------------------------------------------------------- files
    def save(self, path: str | Path) -> Path:
        """Write the memory as an ``.npz`` (keys, slot places, place names, the weights' fingerprint)."""
        path = Path(path)
        meta = {"format": MEMORY_FORMAT, "fingerprint": self.detector.fingerprint, "places": self.places}
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "wb") as f:
                np.savez(f, keys=self._keys.astype(np.float32), slot_place=self._slot_place,
                         meta=np.array(json.dumps(meta)))
        except OSError as exc:
            raise BehavenavError(f"cannot write landmark memory {path}: {exc.strerror or exc}") from None
        return path

    @classmethod
    def load(cls, path: str | Path, detector: LandmarkDetector | None = None) -> "LandmarkMemory":
        """A memory saved by :meth:`save`; BehavenavError naming the file if it is missing, unreadable,
        or was written with other lmpd weights."""
        path = Path(path)
        if not path.is_file():
            raise BehavenavError(f"landmark memory {path} does not exist")
        try:
            with np.load(path, allow_pickle=False) as z:
                keys, slot, meta = z["keys"], z["slot_place"], json.loads(str(z["meta"]))
        except Exception as exc:
            raise BehavenavError(f"landmark memory {path} is unreadable or truncated: {type(exc).__name__}") from None
        if not isinstance(meta, dict) or meta.get("format") != MEMORY_FORMAT:
            raise BehavenavError(f"{path} is not a behavenav landmark memory")
        mem = cls(detector)
        if meta.get("fingerprint") != mem.detector.fingerprint:
            raise BehavenavError(f"landmark memory {path} was written with other lmpd weights "
                                 f"({meta.get('fingerprint')} != {mem.detector.fingerprint}); write it again")
        places = list(meta.get("places", []))
        if len(slot) and (slot.min() < 0 or slot.max() >= len(places)) or len(keys) != len(slot):
            raise BehavenavError(f"landmark memory {path} is inconsistent (slots do not match places)")
        mem.places, mem._keys, mem._slot_place = places, keys.astype(np.float32), slot.astype(np.int64)
        return mem
