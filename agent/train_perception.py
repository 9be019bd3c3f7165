"""Training of the perception models ``pd`` (place type) and ``lmpd`` (landmark memory), and the
targeted views they are trained on.

Data, and why not the navigation datasets: ``behavenav datagen`` records expert runs, which see most
landmarks only in passing and keep RGB for a fraction of frames.  Perception wants *targeted* views, so
:func:`make_perception_data` renders them directly in :class:`sim.world.World` (one render gives the
image and its segmentation mask, via :func:`sim.datagen.render`), one ``.npz`` per building:

* **place views** (kind 0): free poses in offices, corridors and halls, the same number of each type;
  in corridors the robot mostly looks along the corridor (heading +- 20 deg, a third of them any way);
  views that face a wall closer than ``MIN_AHEAD`` m are redrawn (a wall at arm's length carries no
  place type: a robot that navigates never looks like that for long);
* **landmark views** (kind 1): each picture seen from 0.8 to 5 m (x2 for hall pictures, which are twice
  as large), up to 55 deg off its normal, anywhere in the image (yaw jitter +-30 deg); and for every
  third of them **the same pose with the pictures hidden** (kind 2): the hardest "no landmark" image;
* **tour views** (kind 3): what a guided tour writes into a building's memory, three per picture,
  from 1.2 to 2.5 m (x2 in halls), within 30 deg of the normal, roughly centred;
* **passing views** (kind 4): what the executor sees while a ``cf`` drives past a picture: looking
  along its wall from 0.4 to 1.6 m off it (a corridor's width) and 1 to 6 m before it (x2 in halls),
  so the picture is 35 to 85 deg off its normal, steeper than any landmark view.  Drawn after all
  other views with their own random stream, so the views of kinds 0-3 do not depend on them.

**Designs are held out**: a building's pictures are redrawn (deterministically from its seed) from a
set of designs that depends on its split: training buildings only from ``TRAIN_DESIGNS`` (design % 5 != 0),
validation and evaluation buildings only from ``HELD_OUT_DESIGNS`` (design % 5 == 0), so what the memory
recognises at validation and evaluation are pictures that the network never saw.  In training
buildings made with ``sibling_share`` (``behavenav datagen --perception --sibling-share F``) that share of
the pictures is drawn to share ground and figure colour with another (:func:`sibling_designs`), so that
the memory learns to tell them apart by shape; validation and evaluation always draw designs at random.
Labels (place type, the most visible landmark, its pixels and box) are ground truth.

Training: ``pd`` is plain supervised classification (Adam, class-balanced loss, horizontal flips) on
the *navigation views* (:func:`navigation_view`) among all rendered views; ``lmpd`` is trained
*episodically*, the way it is used: each step picks a training building, writes the keys of most of
its pictures (up to 12) from one tour view each (pooled over the picture's regions around the one that
most overlaps its box, as :meth:`agent.perception.LandmarkDetector.keys` writes them at run time),
keeps the others unwritten, and asks 24 queries (views of written pictures, of unwritten ones, and
views without a picture) to pick the right place or "unknown" through the softmax with the constant
unknown score.  Two helpers make it learn in minutes on a CPU: the region weights (objectness) are
teacher-forced from the boxes for the first 40% of the steps, and an auxiliary linear head (training
only, not saved) classifies the design at the picture's region among all designs.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from agent.errors import BehavenavError
from agent.vocabulary import PLACE_TYPES
from sim.floorplan import LANDMARK_POOL, LANDMARK_SIZE, FloorPlan
from sim.robot import FOV_DEG, IMAGE_HEIGHT, IMAGE_WIDTH, ROBOT_RADIUS
from sim.splits import split_of

MODELS = ("pd", "lmpd")
DATA_FORMAT = "behavenav-perception-data"
DATA_VERSION = 1
MANIFEST = "manifest.json"

#: design splits (see the module docstring)
HELD_OUT_DESIGNS: tuple[int, ...] = tuple(d for d in range(LANDMARK_POOL) if d % 5 == 0)
#: validation buildings (disjoint from evaluation buildings) show held-out designs too: validation
#: figures are a training curve only (fixed epochs, no early stopping or selection on them)
VAL_DESIGNS: tuple[int, ...] = HELD_OUT_DESIGNS
TRAIN_DESIGNS: tuple[int, ...] = tuple(d for d in range(LANDMARK_POOL) if d % 5 != 0)
DESIGNS_OF_SPLIT = {"train": TRAIN_DESIGNS, "val": VAL_DESIGNS, "eval": HELD_OUT_DESIGNS}

KIND_NAMES = ("place", "landmark", "hidden", "tour", "passing")
PASS_KIND = 4
MIN_AHEAD = 1.0          # m of free view straight ahead for a place view
MIN_LANDMARK_PX = 100    # a picture this large (pixels) "is in the image" (datagen's landmark_min_pixels)
OFFICES = 16             # offices per building (datagen's default)

DEFAULT_EPOCHS = {"pd": 10, "lmpd": 8}   # the shipped weights


# =========================================================================================== buildings
def perception_building(seed: int, split: str, offices: int = OFFICES, sibling_share: float = 0.0) -> FloorPlan:
    """The floor plan of building ``seed`` with its pictures redrawn from the designs of ``split``
    (deterministic per seed), so that no design crosses between training, validation and evaluation.
    ``sibling_share`` > 0 (training buildings only): draw that share as colour siblings (:func:`sibling_designs`)."""
    from sim.floorplan import generate
    pool = DESIGNS_OF_SPLIT.get(split)
    if pool is None:
        raise BehavenavError(f"unknown design split {split!r}; accepted: {', '.join(DESIGNS_OF_SPLIT)}")
    plan = generate(int(seed), int(offices))
    if len(plan.landmarks) > len(pool):
        raise BehavenavError(f"building {seed} has {len(plan.landmarks)} pictures, more than the "
                             f"{len(pool)} designs of split {split!r}; use fewer offices")
    rng = np.random.default_rng([int(seed), 0x9E5])
    if split == "train" and sibling_share > 0:
        designs = sibling_designs(rng, pool, len(plan.landmarks), sibling_share)
    else:
        designs = rng.choice(np.array(pool), size=len(plan.landmarks), replace=False)
    plan.landmarks = [dataclasses.replace(lm, design=int(d)) for lm, d in zip(plan.landmarks, designs)]
    return plan


def sibling_designs(rng: np.random.Generator, pool, n: int, share: float, max_group: int = 3) -> list[int]:
    """``n`` distinct designs of ``pool``, about ``share`` of them drawn to share ground and figure
    colour with an earlier one (at most ``max_group`` pictures of one colour pair).  Why: a building's memory must tell such pictures apart by shape, and at
    the natural rate too few training episodes hold them (lmpd took one for the other in exploration)."""
    from sim.landmark_designs import design_factors
    by_colour: dict[tuple[int, int], list[int]] = {}
    for d in pool:
        by_colour.setdefault(design_factors(int(d))[:2], []).append(int(d))
    chosen: list[int] = []
    taken: set[int] = set()
    for _ in range(n):
        pick = None
        if chosen and rng.random() < share:
            colours = design_factors(chosen[int(rng.integers(len(chosen)))])[:2]
            free = [d for d in by_colour[colours] if d not in taken]
            if free and len(by_colour[colours]) - len(free) < max_group:
                pick = int(rng.choice(free))
        if pick is None:
            free = [int(d) for d in pool if int(d) not in taken]
            pick = int(rng.choice(free))
        chosen.append(pick)
        taken.add(pick)
    return chosen


def free_ahead(boxes: np.ndarray, x: float, y: float, yaw: float, cap: float = 20.0) -> float:
    """Distance (m) from (x, y) along ``yaw`` to the first wall box (rows x0, y0, x1, y1)."""
    dx, dy = math.cos(yaw), math.sin(yaw)
    dx = dx if abs(dx) > 1e-9 else 1e-9
    dy = dy if abs(dy) > 1e-9 else 1e-9
    tx1, tx2 = (boxes[:, 0] - x) / dx, (boxes[:, 2] - x) / dx
    ty1, ty2 = (boxes[:, 1] - y) / dy, (boxes[:, 3] - y) / dy
    tmin = np.maximum(np.minimum(tx1, tx2), np.minimum(ty1, ty2))
    tmax = np.minimum(np.maximum(tx1, tx2), np.maximum(ty1, ty2))
    hit = (tmax >= np.maximum(tmin, 0.0))
    if not hit.any():
        return cap
    return float(min(cap, np.maximum(tmin[hit], 0.0).min()))


# =========================================================================================== poses
#: what counts as a *navigation view* of a place type (what the robot sees while it moves there): in
#: an office at least OFFICE_AHEAD m of free view ahead (it looks across the room, not at a wall), in a
#: hall HALL_AHEAD m, in a corridor MIN_AHEAD m and a heading within CORRIDOR_YAW_DEG of the corridor's
#: axis (a robot only looks sideways into an office door while it turns into it, where the place type
#: is about to change anyway).  pd is trained and evaluated on these views.
OFFICE_AHEAD = 1.5
HALL_AHEAD = 2.5
CORRIDOR_YAW_DEG = 40.0


def navigation_view(plan: FloorPlan, boxes: np.ndarray, pose, place_type: str | None = None) -> bool:
    """Whether ``pose`` is a navigation view of its place type (see OFFICE_AHEAD and friends)."""
    x, y, yaw = (float(v) for v in pose)
    place_type = place_type or plan.place_type_at(x, y)
    ahead = free_ahead(boxes, x, y, yaw)
    if place_type == "office":
        return ahead >= OFFICE_AHEAD
    if place_type == "hall":
        return ahead >= HALL_AHEAD
    if place_type != "corridor" or ahead < MIN_AHEAD:
        return False
    lim = math.radians(CORRIDOR_YAW_DEG)
    for c in plan.corridors:
        s_, lat = (x, y - c.c) if c.axis == "x" else (y, x - c.c)
        if abs(lat) <= 1.2 and c.s0 - 1.2 <= s_ <= c.s1 + 1.2:
            base = 0.0 if c.axis == "x" else math.pi / 2
            d = abs((yaw - base + math.pi / 2) % math.pi - math.pi / 2)      # to the axis, either way
            if d <= lim:
                return True
    return False


def _place_pose(plan: FloorPlan, boxes, rng, place_type: str, tries: int = 200):
    from sim.kinematics import disc_free, wrap_angle
    inset = ROBOT_RADIUS + 0.1
    for _ in range(tries):
        if place_type == "office":
            r = plan.offices[rng.integers(len(plan.offices))].rect
            x, y, yaw = rng.uniform(r.x0 + inset, r.x1 - inset), rng.uniform(r.y0 + inset, r.y1 - inset), rng.uniform(-math.pi, math.pi)
        elif place_type == "hall":
            if not plan.halls:
                return None
            r = plan.halls[rng.integers(len(plan.halls))].rect
            x, y, yaw = rng.uniform(r.x0 + inset, r.x1 - inset), rng.uniform(r.y0 + inset, r.y1 - inset), rng.uniform(-math.pi, math.pi)
        else:
            c = plan.corridors[rng.integers(len(plan.corridors))]
            x, y = c.point(rng.uniform(c.s0, c.s1), rng.uniform(-0.6, 0.6))
            if rng.random() < 2 / 3:
                yaw = c.heading("r" if rng.random() < 0.5 else "l") + rng.normal(0.0, math.radians(20))
            else:
                yaw = rng.uniform(-math.pi, math.pi)
        if plan.place_type_at(x, y) != place_type or not disc_free(plan, x, y):
            continue
        if not navigation_view(plan, boxes, (x, y, yaw), place_type):
            continue
        return (float(x), float(y), float(wrap_angle(yaw)))
    return None


def _landmark_pose(plan: FloorPlan, lm, rng, dist, max_angle_deg: float, jitter_deg: float, tries: int = 60):
    from sim.kinematics import disc_free, wrap_angle
    nx_, ny_ = lm.normal
    tx, ty = -ny_, nx_
    k = lm.size / LANDMARK_SIZE
    for _ in range(tries):
        d = rng.uniform(dist[0], dist[1]) * k
        th = math.radians(rng.uniform(-max_angle_deg, max_angle_deg))
        x = lm.x + d * (math.cos(th) * nx_ + math.sin(th) * tx)
        y = lm.y + d * (math.cos(th) * ny_ + math.sin(th) * ty)
        if plan.place_type_at(x, y) is None or not disc_free(plan, x, y):
            continue
        yaw = math.atan2(lm.y - y, lm.x - x) + math.radians(rng.uniform(-jitter_deg, jitter_deg))
        return (float(x), float(y), float(wrap_angle(yaw)))
    return None


def _passing_pose(plan: FloorPlan, lm, rng, off_wall=(0.4, 1.6), before=(1.0, 6.0), tries: int = 60):
    """A pose looking along the picture's wall towards it, as a robot driving past it looks."""
    from sim.kinematics import disc_free, wrap_angle
    nx_, ny_ = lm.normal
    tx, ty = -ny_, nx_
    k = lm.size / LANDMARK_SIZE
    for _ in range(tries):
        a = rng.uniform(*off_wall) * k
        s = rng.uniform(*before) * k * (1 if rng.random() < 0.5 else -1)
        x, y = lm.x + a * nx_ + s * tx, lm.y + a * ny_ + s * ty
        if plan.place_type_at(x, y) is None or not disc_free(plan, x, y):
            continue
        yaw = math.atan2(-s * ty, -s * tx) + rng.normal(0.0, math.radians(12))
        return (float(x), float(y), float(wrap_angle(yaw)))
    return None


def _edge_pose(plan: FloorPlan, lm, rng, tries: int = 60):
    """A pose 1-4 m from the picture that has it at the left or right edge of the frame, its centre
    from 8 deg inside to 4 deg outside the border: the frame cuts the picture, as it does when a robot
    turns past one (lmpd's weakest views, session 17)."""
    from sim.kinematics import wrap_angle
    base = _landmark_pose(plan, lm, rng, (1.0, 4.0), 45.0, 0.0, tries)
    if base is None:
        return None
    side = 1.0 if rng.random() < 0.5 else -1.0
    off = math.radians(FOV_DEG / 2 - rng.uniform(-4.0, 8.0))
    return (base[0], base[1], float(wrap_angle(base[2] + side * off)))


# =========================================================================================== rendering
class _Recorder:
    """Renders poses of one World and keeps per-frame columns."""

    def __init__(self, world, plan: FloorPlan) -> None:
        self.world, self.plan = world, plan
        self.body_to_lm = {b: plan.landmarks[lid] for lid, b in world.landmark_bodies.items()}
        self.cols: dict[str, list] = {k: [] for k in ("rgb", "place_type", "landmark", "landmark_pixels",
                                                      "landmark_total", "landmark_box", "landmark_place",
                                                      "design", "kind", "pose", "target", "places_in_view")}

    def render(self, pose):
        from sim.datagen import render
        rgb, seg = render(self.world, pose)
        ids, counts = np.unique(seg, return_counts=True)
        best, best_n, total, in_view = None, 0, 0, []
        for body, n in zip(ids.tolist(), counts.tolist()):
            if body in self.body_to_lm:
                total += n
                if n >= MIN_LANDMARK_PX:
                    in_view.append(self.body_to_lm[body].place)
                if n > best_n:
                    best, best_n = body, n
        box = (-1, -1, -1, -1)
        if best is not None:
            rows, cols = np.nonzero(seg == best)
            box = (int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1)
        return (rgb, (self.body_to_lm[best] if best is not None else None), best_n, total, box,
                ",".join(sorted(in_view)))

    def add(self, pose, kind: int, target: int = -1, rendered=None):
        rgb, lm, n, total, box, in_view = rendered if rendered is not None else self.render(pose)
        pt = self.plan.place_type_at(pose[0], pose[1])
        c = self.cols
        c["rgb"].append(rgb)
        c["place_type"].append(PLACE_TYPES.index(pt) if pt in PLACE_TYPES else -1)
        c["landmark"].append(lm.id if lm is not None else -1)
        c["landmark_pixels"].append(n)
        c["landmark_total"].append(total)
        c["landmark_box"].append(box)
        c["landmark_place"].append(lm.place if lm is not None else "")
        c["design"].append(lm.design if lm is not None else -1)
        c["kind"].append(kind)
        c["pose"].append(pose)
        c["target"].append(target)
        c["places_in_view"].append(in_view)

    def arrays(self) -> dict[str, np.ndarray]:
        c, n = self.cols, len(self.cols["kind"])
        return {
            "rgb": np.array(c["rgb"], np.uint8).reshape(n, IMAGE_HEIGHT, IMAGE_WIDTH, 3),
            "place_type": np.array(c["place_type"], np.int8),
            "landmark": np.array(c["landmark"], np.int16),
            "landmark_pixels": np.array(c["landmark_pixels"], np.int32),
            "landmark_total": np.array(c["landmark_total"], np.int32),
            "landmark_box": np.array(c["landmark_box"], np.int16).reshape(n, 4),
            "landmark_place": np.array(c["landmark_place"], dtype="<U16"),
            "design": np.array(c["design"], np.int16),
            "kind": np.array(c["kind"], np.int8),
            "pose": np.array(c["pose"], np.float32).reshape(n, 3),
            "target": np.array(c["target"], np.int16),
            "places_in_view": np.array(c["places_in_view"], dtype="<U64"),
        }


def _aimed_views(rec: _Recorder, lm, sample, n: int, tries: int, min_px: int):
    """Up to ``n`` (pose, render) pairs of poses from ``sample()`` (None: give up) in which picture
    ``lm`` is the most visible one, with at least ``min_px`` pixels; at most ``tries`` draws."""
    got = 0
    for _ in range(tries):
        if got >= n:
            return
        pose = sample()
        if pose is None:
            return
        r = rec.render(pose)
        if r[1] is None or r[1].id != lm.id or r[2] < min_px:
            continue
        yield pose, r
        got += 1


def render_building_views(plan: FloorPlan, seed: int, place_views: int = 40, landmark_views: int = 6,
                          tour_views: int = 3, hidden_every: int = 3, passing_views: int = 0,
                          edge_views: int = 0) -> dict[str, np.ndarray]:
    """All perception views of one building (see the module docstring), as per-frame arrays; ``target``
    is the landmark a landmark/tour view was aimed at (-1 for place views)."""
    from sim.kinematics import wall_boxes
    from sim.world import World
    rng = np.random.default_rng([int(seed), 0x5EE])
    boxes = wall_boxes(plan)
    with World(plan) as world:
        rec = _Recorder(world, plan)
        for pt in PLACE_TYPES:
            for _ in range(place_views):
                pose = _place_pose(plan, boxes, rng, pt)
                if pose is not None:
                    rec.add(pose, 0)
        for lm in plan.landmarks:
            sample = partial(_landmark_pose, plan, lm, rng, (0.8, 5.0), 55.0, 30.0)
            for got, (pose, r) in enumerate(_aimed_views(rec, lm, sample, landmark_views, landmark_views * 3, 30)):
                rec.add(pose, 1, lm.id, r)
                if got % hidden_every == 0:
                    world.set_landmarks_visible(False)
                    rec.add(pose, 2, lm.id)
                    world.set_landmarks_visible(True)
            sample = partial(_landmark_pose, plan, lm, rng, (1.2, 2.5), 30.0, 8.0)
            for pose, r in _aimed_views(rec, lm, sample, tour_views, tour_views * 6, 2 * MIN_LANDMARK_PX):
                rec.add(pose, 3, lm.id, r)
        prng = np.random.default_rng([int(seed), 0x9A55])
        for lm in plan.landmarks:
            for pose, r in _aimed_views(rec, lm, partial(_passing_pose, plan, lm, prng), passing_views,
                                        passing_views * 3, 30):
                rec.add(pose, PASS_KIND, lm.id, r)
        erng = np.random.default_rng([int(seed), 0xED6E])
        for lm in plan.landmarks:       # landmark views (kind 1) with the picture cut by the frame
            for pose, r in _aimed_views(rec, lm, partial(_edge_pose, plan, lm, erng), edge_views,
                                        edge_views * 3, 30):
                rec.add(pose, 1, lm.id, r)
    return rec.arrays()


# =========================================================================================== data folders
def _building_task(args) -> dict:
    folder, split, index, seed, offices, place_views, landmark_views, passing_views, sibling_share, edge_views = args
    from sim.splits import building_seed
    bseed = building_seed(split, index)
    name = f"{split}-{index:05d}.npz"
    path = Path(folder) / name
    if not path.is_file():
        plan = perception_building(bseed, split, offices, sibling_share)
        arrays = render_building_views(plan, seed * 1_000_003 + bseed, place_views, landmark_views,
                                       passing_views=passing_views, edge_views=edge_views)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez_compressed(tmp, building=np.int64(bseed), **arrays)
        tmp.replace(path)
    with np.load(path) as z:
        n = int(z["kind"].shape[0])
    return {"file": name, "split": split, "index": index, "building": bseed, "frames": n}


def make_perception_data(out: str | Path, buildings: int = 60, seed: int = 0, val_buildings: int | None = None,
                         offices: int = OFFICES, workers: int = 1, place_views: int = 40, landmark_views: int = 6,
                         progress: bool = True, passing_views: int = 4, sibling_share: float = 0.0,
                         edge_views: int = 0) -> Path:
    """Render the perception views of ``buildings`` training buildings (``building_seed('train', i)``)
    and ``val_buildings`` validation buildings into ``out`` (one npz per building plus manifest.json).
    Resumable: finished buildings are kept.  Returns the manifest path."""
    from tqdm import tqdm
    if buildings < 1:
        raise BehavenavError(f"buildings must be >= 1, got {buildings}")
    val_buildings = max(1, buildings // 10) if val_buildings is None else int(val_buildings)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    params = {"seed": seed, "offices": offices, "place_views": place_views, "landmark_views": landmark_views,
              "passing_views": passing_views, "width": IMAGE_WIDTH, "height": IMAGE_HEIGHT, "fov_deg": FOV_DEG}
    if not 0.0 <= sibling_share <= 1.0:
        raise BehavenavError(f"sibling share must be from 0 to 1, got {sibling_share}")
    if sibling_share > 0:   # only then, so that folders made before the option existed stay valid
        params["sibling_share"] = sibling_share
    if edge_views < 0:
        raise BehavenavError(f"edge views must be >= 0, got {edge_views}")
    if edge_views > 0:      # likewise
        params["edge_views"] = edge_views
    mpath = out / MANIFEST
    if mpath.is_file():
        old = json.loads(mpath.read_text())
        if old.get("params") != params:
            raise BehavenavError(f"{out} holds perception data of other parameters ({old.get('params')}); use another folder")
    mpath.write_text(json.dumps({"format": DATA_FORMAT, "version": DATA_VERSION, "params": params,
                                 "complete": False, "buildings": []}, indent=1))
    tasks = [(str(out), "train", i, seed, offices, place_views, landmark_views, passing_views, sibling_share,
              edge_views) for i in range(buildings)]
    # validation buildings get the views that evaluation renders, whatever training is given
    tasks += [(str(out), "val", i, seed, offices, place_views, landmark_views, passing_views, 0.0, 0)
              for i in range(val_buildings)]
    t0 = time.time()
    bar = tqdm(total=len(tasks), unit="building", desc="perception data", disable=not progress)
    done = []
    if workers > 1:
        import multiprocessing as mp
        with mp.get_context("spawn").Pool(workers) as pool:
            for r in pool.imap(_building_task, tasks):
                done.append(r)
                bar.update(1)
    else:
        for t in tasks:
            done.append(_building_task(t))
            bar.update(1)
    bar.close()
    mpath.write_text(json.dumps({"format": DATA_FORMAT, "version": DATA_VERSION, "params": params, "complete": True,
                                 "seconds": round(time.time() - t0, 1), "buildings": done}, indent=1))
    return mpath


def read_perception_data(folder: str | Path, split: str, fields=None) -> list[dict[str, np.ndarray]]:
    """The per-building arrays of ``split`` ('train' or 'val') of a perception data folder."""
    folder = Path(folder)
    mpath = folder / MANIFEST
    if not mpath.is_file():
        raise BehavenavError(f"{folder} is not a perception data folder: no {MANIFEST} there (make one with "
                             f"`python -m agent.train_perception make-data --out {folder}`)")
    try:
        m = json.loads(mpath.read_text())
    except (OSError, ValueError) as exc:
        raise BehavenavError(f"cannot read {mpath}: {exc}") from None
    if m.get("format") != DATA_FORMAT:
        hint = " (a datagen dataset? perception trains on targeted views: `python -m agent.train_perception make-data`)" \
            if m.get("format") == "behavenav-datagen" else ""
        raise BehavenavError(f"{mpath} is not a perception data manifest{hint}")
    if m.get("version") != DATA_VERSION:
        raise BehavenavError(f"{mpath} has version {m.get('version')}; this code reads {DATA_VERSION}")
    out = []
    for b in m["buildings"]:
        if b["split"] != split:
            continue
        try:
            with np.load(folder / b["file"], allow_pickle=False) as z:
                out.append({k: z[k] for k in (fields or z.files)})
        except (OSError, ValueError, KeyError) as exc:
            raise BehavenavError(f"cannot read {folder / b['file']}: {exc}") from None
    if not out:
        raise BehavenavError(f"{folder} has no {split} buildings")
    return out


# =========================================================================================== helpers
def pd_input(rgb: np.ndarray, channels: int = 1, size: tuple[int, int] | None = None) -> np.ndarray:
    """(N, C, *size) float32 pd input from (N, 120, 160, 3) uint8 RGB or (N, 120, 160) gray: gray as
    World.camera_gray computes it (ITU-R 601, OpenCV), then area averaging to ``size``."""
    from agent.perception import downsample_place_input
    return downsample_place_input(rgb, channels, size)


def region_targets(boxes: np.ndarray, grid: tuple[int, int], size=(IMAGE_HEIGHT, IMAGE_WIDTH)) -> tuple[np.ndarray, np.ndarray]:
    """For (N, 4) boxes (x0, y0, x1, y1; -1s for none): (N, R) overlap fractions of each grid cell with
    the box, and (N,) index of the cell that most overlaps it (-1 for none)."""
    rows, cols = grid
    H, W = size
    ys = np.linspace(0, H, rows + 1)
    xs = np.linspace(0, W, cols + 1)
    b = boxes.astype(np.float32)
    ox = np.clip(np.minimum(b[:, None, 2], xs[None, 1:]) - np.maximum(b[:, None, 0], xs[None, :-1]), 0, None)  # (N, cols)
    oy = np.clip(np.minimum(b[:, None, 3], ys[None, 1:]) - np.maximum(b[:, None, 1], ys[None, :-1]), 0, None)  # (N, rows)
    area = (oy[:, :, None] * ox[:, None, :]).reshape(len(b), rows * cols)
    cell = (H / rows) * (W / cols)
    frac = area / cell
    best = np.where(area.max(1) > 0, area.argmax(1), -1)
    frac[boxes[:, 0] < 0] = 0
    best[boxes[:, 0] < 0] = -1
    return frac.astype(np.float32), best


def _plot(path: Path, series: dict[str, tuple[list, list]], title: str, xlabel: str) -> Path:
    """A small line chart (Pillow only): one coloured line per series, y axis from 0 to the max."""
    from PIL import Image, ImageDraw
    W, H, L, R, T, B = 640, 400, 60, 20, 30, 40
    img = Image.new("RGB", (W, H), "white")
    d = ImageDraw.Draw(img)
    xs_all = [x for xs, _ in series.values() for x in xs] or [0, 1]
    ys_all = [y for _, ys in series.values() for y in ys if math.isfinite(y)] or [0, 1]
    x0, x1 = min(xs_all), max(xs_all) if max(xs_all) > min(xs_all) else min(xs_all) + 1
    y1 = max(ys_all) * 1.05 if max(ys_all) > 0 else 1.0
    px = lambda x: L + (x - x0) / (x1 - x0) * (W - L - R)
    py = lambda y: H - B - min(max(y, 0), y1) / y1 * (H - T - B)
    d.rectangle([L, T, W - R, H - B], outline="black")
    for k in range(5):
        yv = y1 * k / 4
        d.line([L - 4, py(yv), L, py(yv)], fill="black")
        d.text((4, py(yv) - 6), f"{yv:.3g}", fill="black")
    d.text((L, H - B + 8), f"{x0:g}", fill="black")
    d.text((W - R - 40, H - B + 8), f"{x1:g}", fill="black")
    d.text((W // 2 - 30, H - B + 20), xlabel, fill="black")
    d.text((L, 8), title, fill="black")
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd"]
    for i, (name, (xs, ys)) in enumerate(series.items()):
        col = colours[i % len(colours)]
        pts = [(px(x), py(y)) for x, y in zip(xs, ys) if math.isfinite(y)]
        if len(pts) > 1:
            d.line(pts, fill=col, width=2)
        for p_ in pts if len(pts) < 40 else []:
            d.ellipse([p_[0] - 2, p_[1] - 2, p_[0] + 2, p_[1] + 2], fill=col)
        d.text((W - R - 150, T + 6 + 14 * i), name, fill=col)
    path.parent.mkdir(parents=True, exist_ok=True)
    img.save(path)
    return path


def _smooth(values: list[float], k: int = 25) -> list[float]:
    if not values:
        return []
    a = np.asarray(values, float)
    c = np.cumsum(np.insert(a, 0, 0.0))
    return [float((c[i + 1] - c[max(0, i + 1 - k)]) / (i + 1 - max(0, i + 1 - k))) for i in range(len(a))]


def _schedule(opt, steps: int, warm: float):
    """Linear warm-up over ``warm`` of the steps, then cosine decay to 2% of the learning rate."""
    import torch
    w = max(1, int(steps * warm))

    def f(i: int) -> float:
        if i < w:
            return (i + 1) / w
        t = (i - w) / max(1, steps - w)
        return 0.02 + 0.98 * 0.5 * (1 + math.cos(math.pi * min(1.0, t)))
    return torch.optim.lr_scheduler.LambdaLR(opt, f)


def _seed_everything(seed: int) -> np.random.Generator:
    import random
    import torch
    random.seed(seed)
    torch.manual_seed(seed)
    return np.random.default_rng(seed)


# =========================================================================================== pd
def _pd_arrays(buildings: list[dict], channels: int, kinds=(0, 1, 2, 3), size=None) -> tuple[np.ndarray, np.ndarray]:
    """pd inputs and labels of the navigation views (:func:`navigation_view`) among ``kinds``."""
    from sim.kinematics import wall_boxes
    xs, ys = [], []
    for b in buildings:
        split = split_of(int(b["building"]))
        plan = perception_building(int(b["building"]), "eval" if split == "eval" else split, int(b.get("offices", OFFICES)))
        boxes = wall_boxes(plan)
        nav = np.array([t >= 0 and navigation_view(plan, boxes, p, PLACE_TYPES[t])
                        for p, t in zip(b["pose"], b["place_type"])], bool)
        keep = nav & np.isin(b["kind"], kinds)
        xs.append(pd_input(b["rgb"][keep], channels, size))
        ys.append(b["place_type"][keep].astype(np.int64))
    return np.concatenate(xs), np.concatenate(ys)


def pd_confusion(pred: np.ndarray, true: np.ndarray) -> list[list[int]]:
    n = len(PLACE_TYPES)
    m = np.zeros((n, n), int)
    np.add.at(m, (true, pred), 1)
    return m.tolist()


def train_pd(data, out, epochs: int | None, seed: int, arch: dict | None = None, batch: int = 128,
             lr: float = 2e-3, progress: bool = True) -> dict:
    import torch
    import torch.nn.functional as F
    from tqdm import tqdm
    from agent.perception_models import PD_ARCH, PlaceNet
    from agent.weights import save_weights
    t0 = time.time()
    epochs = epochs or DEFAULT_EPOCHS["pd"]
    rng = _seed_everything(seed)
    arch = {**PD_ARCH, **(arch or {})}
    size = (arch["height_px"], arch["width_px"])
    x, y = _pd_arrays(read_perception_data(data, "train"), arch["channels"], size=size)
    vx, vy = _pd_arrays(read_perception_data(data, "val"), arch["channels"], kinds=(0,), size=size)
    net = PlaceNet(**arch)
    flat = x.transpose(1, 0, 2, 3).reshape(x.shape[1], -1)
    net.norm.set_stats(flat.mean(1), flat.std(1))
    counts = np.bincount(y, minlength=len(PLACE_TYPES)).astype(np.float64)
    weight = torch.tensor(counts.sum() / np.maximum(counts, 1) / len(PLACE_TYPES), dtype=torch.float32)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    steps = epochs * math.ceil(len(x) / batch)
    sched = _schedule(opt, steps, 0.15)
    xt, yt = torch.from_numpy(x), torch.from_numpy(y)
    losses, val_x, val_acc = [], [], []
    bar = tqdm(total=steps, desc="train pd", unit="step", disable=not progress)
    for epoch in range(epochs):
        net.train()
        order = torch.from_numpy(rng.permutation(len(x)))
        for i in range(0, len(x), batch):
            idx = order[i:i + batch]
            xb, yb = xt[idx], yt[idx]
            flip = torch.from_numpy(rng.random(len(idx)) < 0.5)
            xb = torch.where(flip[:, None, None, None], xb.flip(-1), xb)
            loss = F.cross_entropy(net(xb), yb, weight=weight)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            losses.append(float(loss.detach()))
            bar.update(1)
            bar.set_postfix(loss=f"{np.mean(losses[-20:]):.3f}", epoch=epoch + 1)
        pred = predict_pd_arrays(net, vx)
        val_x.append(len(losses))
        val_acc.append(float((pred == vy).mean()))
        bar.write(f"pd epoch {epoch + 1}: val accuracy {val_acc[-1]:.4f} ({len(vy)} place views, val buildings)")
    bar.close()
    pred = predict_pd_arrays(net, vx)
    out = Path(out)
    validation = {"accuracy": float((pred == vy).mean()), "confusion": pd_confusion(pred, vy), "images": int(len(vy)),
                  "classes": list(PLACE_TYPES)}
    seconds = round(time.time() - t0, 1)
    meta = {"data": str(data), "epochs": epochs, "seed": seed, "train_images": int(len(y)), "validation": validation,
            "seconds": seconds, "mean": net.norm.mean.flatten().tolist(), "std": net.norm.std.flatten().tolist(),
            "command": f"behavenav train --model pd --data {data} --out {out} --epochs {epochs} --seed {seed}"}
    path = save_weights(out / "pd.pt", "pd", arch, net.state_dict(), meta)
    plot = _plot(out / "pd-loss.png", {"train loss (smoothed)": (list(range(1, len(losses) + 1)), _smooth(losses)),
                                       "val error x10": (val_x, [10 * (1 - a) for a in val_acc])},
                 "pd: training loss and validation error", "step")
    return {"weights": str(path), "plot": str(plot), "validation": validation, "seconds": seconds,
            "epochs": epochs, "train_images": int(len(y))}


def predict_pd_arrays(net, x: np.ndarray, batch: int = 512) -> np.ndarray:
    import torch
    net.eval()
    out = []
    with torch.inference_mode():
        for i in range(0, len(x), batch):
            out.append(net(torch.from_numpy(x[i:i + batch])).argmax(1).numpy())
    return np.concatenate(out) if out else np.zeros(0, int)


# =========================================================================================== lmpd
class _LmpdBuilding:
    """Index of one building's frames for episodic training."""

    def __init__(self, b: dict, grid) -> None:
        self.rgb = b["rgb"]
        self.kind, self.lm, self.px = b["kind"], b["landmark"].astype(int), b["landmark_pixels"]
        self.total = b["landmark_total"]
        self.design = b["design"].astype(int)
        self.frac, self.best = region_targets(b["landmark_box"], grid)
        tour = (self.kind == 3) & (self.px >= 2 * MIN_LANDMARK_PX)
        self.tours: dict[int, np.ndarray] = {}
        for lid in np.unique(self.lm[tour]):
            self.tours[int(lid)] = np.nonzero(tour & (self.lm == lid))[0]
        query = self.kind != 3
        self.pos = np.nonzero(query & (self.px >= MIN_LANDMARK_PX))[0]
        self.neg = np.nonzero(query & (self.total == 0))[0]


def _rgb_stats(parts) -> tuple[np.ndarray, np.ndarray]:
    """Per-channel mean and std of the pixels of a stream of (N, H, W, 3) uint8 arrays, accumulated in
    float64 one array at a time: a float64 copy of ~50 frames of each of 250 buildings takes 6 GB."""
    n, s, ss = 0, np.zeros(3), np.zeros(3)
    for a in parts:
        x = a.reshape(-1, 3).astype(np.float64)
        n, s, ss = n + len(x), s + x.sum(0), ss + (x * x).sum(0)
    mean = s / max(1, n)
    return mean, np.sqrt(np.maximum(ss / max(1, n) - mean * mean, 0.0))


def _lmpd_forward(net, images):
    import torch
    return net.regions(torch.from_numpy(images).permute(0, 3, 1, 2).float())


def train_lmpd(data, out, epochs: int | None, seed: int, arch: dict | None = None, keys_per_place: int = 1,
               max_places: int = 12, queries: int = 24, lr: float = 2e-3, progress: bool = True, teacher: float = 0.4,
               steps_per_epoch: int | None = None, init: str | Path | None = None, pooled_keys: bool = True) -> dict:
    """Episodic training of lmpd (module docstring).  ``init``: an lmpd weight file to continue from
    (its architecture and normalisation are kept; teacher forcing is then not needed: pass teacher=0)."""
    import torch
    import torch.nn.functional as F
    from tqdm import tqdm
    from agent.perception_models import LMPD_ARCH, LandmarkNet, picture_blob, pooled_descriptor
    from agent.weights import save_weights
    t0 = time.time()
    epochs = epochs or DEFAULT_EPOCHS["lmpd"]
    rng = _seed_everything(seed)
    arch = {**LMPD_ARCH, **(arch or {})}
    start = None
    if init is not None:
        from agent.weights import load_state, load_weights
        start = load_weights(Path(init), "lmpd")
        arch = dict(start["arch"])
    net = LandmarkNet(**arch)
    train_b = read_perception_data(data, "train")
    val_b = read_perception_data(data, "val")
    if start is not None:
        load_state(net, start, Path(init))
    else:
        net.norm.set_stats(*_rgb_stats(b["rgb"][:: max(1, len(b["rgb"]) // 50)] for b in train_b))
    blds = [_LmpdBuilding(b, net.grid) for b in train_b]
    blds = [b for b in blds if len(b.tours) >= 2 and len(b.pos) > 0 and len(b.neg) > 0]
    if not blds:
        raise BehavenavError(f"{data}: no training building has two pictures with tour views")
    n_pos = sum(len(b.pos) for b in blds)
    steps_per_epoch = steps_per_epoch or max(1, n_pos // queries)
    steps = epochs * steps_per_epoch
    # auxiliary, training only (not saved): classify the design seen at the picture's region among all
    # designs, a strong signal that makes region descriptors design-specific quickly; the memory's
    # matching (keys F, queries W) is learned on top of them by the episodes
    aux = torch.nn.Linear(net.key.in_features, LANDMARK_POOL)
    opt = torch.optim.Adam(list(net.parameters()) + list(aux.parameters()), lr=lr)
    sched = _schedule(opt, steps, 0.1)
    losses, val_x, val_acc, val_fdr = [], [], [], []
    bar = tqdm(total=steps, desc="train lmpd", unit="step", disable=not progress)
    for step in range(steps):
        net.train()
        b = blds[rng.integers(len(blds))]
        lids = rng.permutation(list(b.tours))
        n_w = int(min(max_places, max(2, round(0.75 * len(lids)))))
        written, unwritten = lids[:n_w], set(lids[n_w:].tolist())
        place_of = {int(l): i for i, l in enumerate(written)}
        key_idx, slot = [], []
        for l in written:
            t = b.tours[int(l)]
            pick = rng.choice(t, size=min(keys_per_place, len(t)), replace=False)
            key_idx += pick.tolist()
            slot += [place_of[int(l)]] * len(pick)
        pos_w = b.pos[np.isin(b.lm[b.pos], written)]
        pos_u = b.pos[np.isin(b.lm[b.pos], list(unwritten))] if unwritten else b.pos[:0]
        nq_u = min(len(pos_u), queries // 4)
        nq_n = queries // 4
        nq_w = queries - nq_u - nq_n
        q_idx = np.concatenate([rng.choice(pos_w, nq_w), rng.choice(pos_u, nq_u) if nq_u else pos_u[:0],
                                rng.choice(b.neg, nq_n)]).astype(int)
        labels = np.array([place_of.get(int(b.lm[i]), n_w) if b.px[i] >= MIN_LANDMARK_PX else n_w for i in q_idx])
        idx = np.concatenate([np.array(key_idx, int), q_idx])
        desc, obj = _lmpd_forward(net, b.rgb[idx])
        nk = len(key_idx)
        target = torch.from_numpy(np.minimum(1.0, b.frac[idx] * 2.0))
        # teacher forcing of the region weights: from the boxes' (target) weights at the start to the
        # network's own sigmoid(objectness) after `teacher` of the steps (what run time uses); with
        # untrained weights, the ~78 background regions drown the picture's cosine
        lam = max(0.0, 1.0 - step / max(1, teacher * steps))
        if pooled_keys:
            # as at run time (LandmarkDetector.keys): pooled over the picture's blob around its box's
            # region, weighted by the teacher-forced region weights as the queries below
            kw = lam * target[:nk] + (1 - lam) * torch.sigmoid(obj[:nk])
            masks = torch.from_numpy(np.stack([picture_blob(p, int(r), net.grid)
                                               for p, r in zip(kw.detach().numpy(), b.best[idx[:nk]])]))
            keys = net.keys(pooled_descriptor(desc[:nk], kw, masks))
        else:
            kbest = torch.from_numpy(b.best[idx[:nk]]).long()
            keys = net.keys(desc[torch.arange(nk), kbest])
        if net.pool in ("weighted", "mean"):
            w = lam * target[nk:] + (1 - lam) * torch.sigmoid(obj[nk:])
            qs = F.normalize(net.query(desc[nk:]), dim=-1) * w.unsqueeze(-1)
        else:
            qs = net.queries(desc[nk:])
        alpha = net.scores(qs, keys, torch.tensor(slot), n_w)
        ce = F.cross_entropy(net.logits(alpha), torch.from_numpy(labels).long())
        bce = F.binary_cross_entropy_with_logits(obj, target, pos_weight=torch.tensor(2.0))
        seen = np.nonzero((b.px[idx] >= MIN_LANDMARK_PX) & (b.design[idx] >= 0))[0]
        cls = F.cross_entropy(aux(desc[torch.from_numpy(seen), torch.from_numpy(b.best[idx[seen]]).long()]),
                              torch.from_numpy(b.design[idx[seen]].astype(np.int64))) if len(seen) else 0.0
        loss = ce + bce + cls
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        losses.append(float(ce.detach()))
        bar.update(1)
        bar.set_postfix(ce=f"{np.mean(losses[-20:]):.3f}", obj=f"{float(bce.detach()):.3f}", cls=f"{float(cls.detach() if torch.is_tensor(cls) else cls):.2f}",
                        scale=f"{float(net.log_scale.detach().exp()):.1f}", unk=f"{float(net.unknown.detach()):.1f}")
        if (step + 1) % steps_per_epoch == 0 or step + 1 == steps:
            v = evaluate_lmpd_buildings(net, val_b)
            val_x.append(step + 1)
            val_acc.append(v["accuracy"])
            val_fdr.append(v["false_detection_rate"])
            bar.write(f"lmpd step {step + 1}: val accuracy {v['accuracy']:.4f} ({v['images']} views), "
                      f"false detections {v['false_detection_rate']:.4f} ({v['negatives']} views without a picture), "
                      f"colour siblings {v['sibling_accuracy'] or 0:.4f} ({v['sibling_images']} views)")
    bar.close()
    validation = evaluate_lmpd_buildings(net, val_b)
    out = Path(out)
    seconds = round(time.time() - t0, 1)
    meta = {"data": str(data), "epochs": epochs, "steps": steps, "seed": seed, "validation": validation,
            "seconds": seconds, "mean": net.norm.mean.flatten().tolist(), "std": net.norm.std.flatten().tolist(),
            "keys_per_place": keys_per_place, "pooled_keys": pooled_keys, "train_designs": "design % 5 != 0", "lr": lr, "teacher": teacher,
            "init": str(init) if init is not None else None,
            "command": f"behavenav train --model lmpd --data {data} --out {out} --epochs {epochs} --seed {seed}"
                       + (f" --init {init}" if init is not None else "")}
    path = save_weights(out / "lmpd.pt", "lmpd", arch, net.state_dict(), meta)
    plot = _plot(out / "lmpd-loss.png", {"train cross-entropy (smoothed)": (list(range(1, len(losses) + 1)), _smooth(losses)),
                                         "val error x10": (val_x, [10 * (1 - a) for a in val_acc]),
                                         "val false detections x10": (val_x, [10 * f for f in val_fdr])},
                 "lmpd: training loss and validation errors", "step")
    return {"weights": str(path), "plot": str(plot), "validation": validation, "seconds": seconds,
            "epochs": epochs, "steps": steps}


def _colour_siblings(b: dict, written) -> list:
    """The written places whose picture shares ground and figure colour with another written one: the
    pairs that only shape tells apart."""
    from collections import Counter
    from sim.landmark_designs import design_factors
    seen = b["design"] >= 0
    design_of = dict(zip(b["landmark_place"][seen].tolist(), b["design"][seen].tolist()))
    colours = {p: design_factors(int(design_of[p]))[:2] for p in written if p in design_of}
    count = Counter(colours.values())
    return [p for p, c in colours.items() if count[c] > 1]


def _at_frame_edge(boxes: np.ndarray) -> np.ndarray:
    """Whether each (x0, y0, x1, y1) picture box touches the image border: the frame cuts the picture."""
    boxes = np.asarray(boxes).reshape(-1, 4)
    return (boxes[:, 0] <= 0) | (boxes[:, 1] <= 0) | (boxes[:, 2] >= IMAGE_WIDTH) | (boxes[:, 3] >= IMAGE_HEIGHT)


def evaluate_lmpd_buildings(net_or_detector, buildings: list[dict], use_boxes: bool = False,
                            leave_out_every: int = 5, failures: list | None = None) -> dict:
    """Per building: write a memory from its tour views (key region picked by the objectness head, or
    by the ground-truth box with ``use_boxes``), leaving every ``leave_out_every``-th place (sorted by
    name) unwritten, then detect on every other view.  Accuracy over views whose most visible picture
    has >= MIN_LANDMARK_PX pixels and marks a written place (also by picture size); false detection
    rate over views with no picture pixel at all (natural ones, and landmark poses with the pictures
    hidden); unwritten rejection rate: views of the unwritten places' pictures answered None; sibling
    accuracy: on views of written pictures that share both colours with another written one; accuracy
    with any picture in view: answered with a written place whose picture has >= MIN_LANDMARK_PX pixels
    in the view, not only the most visible one (two pictures side by side are both right); accuracy with
    the picture at the frame's edge (its box touches the border) and inside the frame, apart.  Passing
    views (kind 4, if the data has them) are counted apart, in ``passing_accuracy``: they are steeper
    than every other view, and are what the executor's cf needs.  ``failures``, when given, gets a
    (building index, view index, true place, answer or None) tuple per wrongly answered view of a written
    picture."""
    from agent.perception import LandmarkDetector, LandmarkMemory
    det = net_or_detector if isinstance(net_or_detector, LandmarkDetector) else LandmarkDetector.from_net(net_or_detector)
    buckets = ((MIN_LANDMARK_PX, 300), (300, 1000), (1000, 10 ** 9))
    c = {"correct": 0, "images": 0, "false_detections": 0, "negatives": 0, "hidden_false": 0, "hidden": 0,
         "places_written": 0, "unwritten_rejected": 0, "unwritten": 0, "passing_correct": 0, "passing": 0,
         "sibling_correct": 0, "sibling_images": 0, "in_view_correct": 0, "in_view_images": 0,
         "edge_correct": 0, "edge_images": 0}
    by = {f"{lo}-{hi if hi < 10 ** 9 else 'max'}px": [0, 0] for lo, hi in buckets}
    for bi, b in enumerate(buildings):
        mem = LandmarkMemory(det)
        tour = np.nonzero((b["kind"] == 3) & (b["landmark_pixels"] >= 2 * MIN_LANDMARK_PX))[0]
        places = b["landmark_place"]
        names = sorted(set(places[tour].tolist()))
        left = {p for i, p in enumerate(names) if leave_out_every and i % leave_out_every == leave_out_every - 1}
        for place in names:
            if place in left:
                continue
            rows = tour[places[tour] == place]
            mem.write(str(place), b["rgb"][rows], boxes=b["landmark_box"][rows] if use_boxes else None)
        c["places_written"] += len(mem)
        passing = np.nonzero(b["kind"] == PASS_KIND)[0]
        passing = passing[(b["landmark_pixels"][passing] >= MIN_LANDMARK_PX) & np.isin(places[passing], mem.places)]
        if len(passing):
            got = mem.detect_batch(b["rgb"][passing])
            c["passing_correct"] += sum(g.place == str(places[i]) for g, i in zip(got, passing))
            c["passing"] += len(passing)
        q = np.nonzero((b["kind"] != 3) & (b["kind"] != PASS_KIND))[0]
        big = q[b["landmark_pixels"][q] >= MIN_LANDMARK_PX]
        unw = big[np.isin(places[big], list(left))] if left else big[:0]
        pos = big[np.isin(places[big], mem.places)]
        if len(unw):
            got = mem.detect_batch(b["rgb"][unw])
            c["unwritten_rejected"] += sum(g.place is None for g in got)
            c["unwritten"] += len(unw)
        neg = q[b["landmark_total"][q] == 0]
        if len(pos):
            got = mem.detect_batch(b["rgb"][pos])
            ok = np.array([g.place == str(places[i]) for g, i in zip(got, pos)])
            if failures is not None:
                failures += [(bi, int(i), str(places[i]), g.place) for g, i, k in zip(got, pos, ok) if not k]
            if "places_in_view" in b:           # data rendered before the column existed lack it
                seen = [set(str(b["places_in_view"][i]).split(",")) for i in pos]
                c["in_view_correct"] += sum(g.place is not None and g.place in v for g, v in zip(got, seen))
                c["in_view_images"] += len(pos)
            c["correct"] += int(ok.sum())
            c["images"] += len(pos)
            edge = _at_frame_edge(b["landmark_box"][pos])
            c["edge_correct"] += int(ok[edge].sum())
            c["edge_images"] += int(edge.sum())
            sib = np.isin(places[pos], _colour_siblings(b, mem.places))
            c["sibling_correct"] += int(ok[sib].sum())
            c["sibling_images"] += int(sib.sum())
            px = b["landmark_pixels"][pos]
            for (lo, hi), key in zip(buckets, by):
                m = (px >= lo) & (px < hi)
                by[key][0] += int(ok[m].sum())
                by[key][1] += int(m.sum())
        if len(neg):
            got = np.array([g.place is not None for g in mem.detect_batch(b["rgb"][neg])])
            hidden = b["kind"][neg] == 2
            c["false_detections"] += int(got.sum())
            c["negatives"] += len(neg)
            c["hidden_false"] += int(got[hidden].sum())
            c["hidden"] += int(hidden.sum())
    return {"accuracy": c["correct"] / max(1, c["images"]),
            "false_detection_rate": c["false_detections"] / max(1, c["negatives"]),
            "false_detection_rate_hidden_pictures": c["hidden_false"] / max(1, c["hidden"]),
            "unwritten_rejection_rate": c["unwritten_rejected"] / max(1, c["unwritten"]),
            "passing_accuracy": c["passing_correct"] / c["passing"] if c["passing"] else None,
            "sibling_accuracy": c["sibling_correct"] / c["sibling_images"] if c["sibling_images"] else None,
            "accuracy_any_picture_in_view": c["in_view_correct"] / c["in_view_images"] if c["in_view_images"] else None,
            "accuracy_picture_at_frame_edge": c["edge_correct"] / c["edge_images"] if c["edge_images"] else None,
            "accuracy_picture_inside_frame": ((c["correct"] - c["edge_correct"]) / (c["images"] - c["edge_images"])
                                              if c["images"] > c["edge_images"] else None),
            "accuracy_by_picture_pixels": {k: (v[0] / v[1] if v[1] else None) for k, v in by.items()},
            "views_by_picture_pixels": {k: v[1] for k, v in by.items()},
            "correct_by_picture_pixels": {k: v[0] for k, v in by.items()}, **c}


# =========================================================================================== entry points
def train(model: str, data, out, epochs: int | None, seed: int, init: str | Path | None = None) -> dict:
    """``behavenav train --model pd|lmpd``: train on a perception data folder (:func:`make_perception_data`);
    ``init`` (lmpd only): an lmpd weight file to continue from."""
    import torch
    if model not in MODELS:
        raise BehavenavError(f"unknown perception model {model!r}; accepted: {' '.join(MODELS)}")
    if init is not None and model != "lmpd":
        raise BehavenavError(f"--init is not supported for {model}; it is for lmpd and the navigational behaviors")
    # OMP_NUM_THREADS, when set, wins (e.g. 1 each to train pd and lmpd side by side)
    torch.set_num_threads(int(os.environ.get("OMP_NUM_THREADS") or max(1, min(os.cpu_count() or 1, 4))))
    if model == "pd":
        return train_pd(data, out, epochs, seed)
    # continuing from trained weights needs no teacher forcing of the region weights
    return train_lmpd(data, out, epochs, seed, init=init, teacher=0.4 if init is None else 0.0)


def main(argv: list[str] | None = None) -> int:
    """``python -m agent.train_perception make-data --out DIR [--buildings N] ...``"""
    import argparse
    p = argparse.ArgumentParser(prog="python -m agent.train_perception")
    sub = p.add_subparsers(dest="cmd", required=True)
    m = sub.add_parser("make-data", help="render targeted perception views of training and validation buildings")
    m.add_argument("--out", required=True)
    m.add_argument("--buildings", type=int, default=60)
    m.add_argument("--val-buildings", type=int, default=None)
    m.add_argument("--seed", type=int, default=0)
    m.add_argument("--workers", type=int, default=1)
    m.add_argument("--offices", type=int, default=OFFICES)
    m.add_argument("--place-views", type=int, default=40)
    m.add_argument("--landmark-views", type=int, default=6)
    m.add_argument("--passing-views", type=int, default=4)
    args = p.parse_args(argv)
    try:
        path = make_perception_data(args.out, args.buildings, args.seed, args.val_buildings, args.offices,
                                    args.workers, args.place_views, args.landmark_views,
                                    passing_views=args.passing_views)
    except BehavenavError as exc:
        print(f"error: {exc}")
        return 1
    print(path.read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
