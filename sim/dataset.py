"""Reading datasets written by ``behavenav datagen`` (sim/datagen.py): manifest, shards, frames.

A dataset folder holds ``manifest.json`` and one ``<behavior>-<index>.npz`` per shard.  Per frame a shard
has ``gray`` (N, 120, 160) uint8, ``cmd`` (N, 3) float32 (vx, vy, omega: the expert's command at the
frame's pose), ``subgoal`` (N, 3) one-hot over SUBGOALS, ``behavior`` (index into BEHAVIORS),
``place_type`` (index into PLACE_TYPES, -1 in a wall), ``kind`` (index into KINDS: expert, jitter,
recovery), ``landmark`` (id of the most visible picture, -1 for none), ``landmark_pixels``,
``landmark_box`` (x0, y0, x1, y1, exclusive ends; -1s for none), ``landmark_place`` (the graph node the
picture marks, '' for none), ``pose`` (x, y, yaw; ground truth, for analysis only), ``building`` (floor
plan seed), ``episode``, ``step`` and ``rgb_index`` (row of ``rgb`` (R, 120, 160, 3) holding the frame in
colour, or -1).  ``meta`` is the shard's own JSON metadata.  Normalise images with the manifest's
``stats`` (mean/std over the whole dataset), as the paper does.
"""
from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Iterable

import numpy as np

from agent.errors import BehavenavError
from sim.datagen import FORMAT, FORMAT_VERSION, KINDS, MANIFEST

__all__ = ["KINDS", "read_manifest", "shard_paths", "load_shard", "load"]


def read_manifest(folder: str | Path) -> dict:
    """The manifest of dataset ``folder``; BehavenavError if there is none or it is not ours."""
    path = Path(folder) / MANIFEST
    if not path.is_file():
        raise BehavenavError(f"{folder} is not a datagen dataset: no {MANIFEST} there")
    try:
        m = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise BehavenavError(f"cannot read {path}: {exc}") from None
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        raise BehavenavError(f"{path} is not a behavenav datagen manifest")
    if m.get("version") != FORMAT_VERSION:
        raise BehavenavError(f"{path} has format version {m.get('version')}; this code reads {FORMAT_VERSION}")
    return m


def shard_paths(folder: str | Path, behaviors: Iterable[str] | None = None) -> list[Path]:
    """Finished shards listed in the manifest (optionally of some behaviors only), in manifest order."""
    m = read_manifest(folder)
    want = None if behaviors is None else set(behaviors)
    return [Path(folder) / s["file"] for s in m["shards"] if want is None or s["behavior"] in want]


def load_shard(path: str | Path, fields: Iterable[str] | None = None) -> dict[str, np.ndarray]:
    """Arrays of one shard (all, or only ``fields``: unread arrays are never decompressed)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            names = z.files if fields is None else list(fields)
            missing = [f for f in names if f not in z.files]
            if missing:
                raise BehavenavError(f"{path} has no field {missing[0]!r}; it has: {' '.join(z.files)}")
            return {f: z[f] for f in names}
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise BehavenavError(f"cannot read shard {path}: {exc}") from None


def load(folder: str | Path, behaviors: Iterable[str] | None = None,
         fields: Iterable[str] = ("gray", "cmd", "subgoal", "behavior", "kind")) -> dict[str, np.ndarray]:
    """Per-frame ``fields`` of every shard (of ``behaviors``), concatenated in manifest order.
    Not for ``rgb``/``rgb_index``/``meta``, which are not per frame: read those per shard."""
    fields = list(fields)
    bad = {"rgb", "rgb_index", "meta"} & set(fields)
    if bad:
        raise BehavenavError(f"load() concatenates per-frame fields; read {sorted(bad)} with load_shard()")
    parts = [load_shard(p, fields) for p in shard_paths(folder, behaviors)]
    if not parts:
        return {f: np.zeros((0,)) for f in fields}
    return {f: np.concatenate([p[f] for p in parts]) for f in fields}
