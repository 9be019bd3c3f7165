"""Exact 2-D kinematics of the robot disc among the walls of a floor plan, without PyBullet.

The expert, its tests and the dataset generator need collisions that are exact and cheap, and the
same rule everywhere: a wall ``(x0, y0)-(x1, y1)`` is the axis-aligned box centred on its segment,
``WALL_THICKNESS`` across, lengthened by half of that at an end where no collinear wall continues (so
corners and T-joints are closed and a 1 m door opening leaves 0.9 m, as the renderer draws it); the
robot is a disc of ``ROBOT_RADIUS``.  The PyBullet world can reuse
:func:`integrate` for its kinematic collision so that rendered and planned motion agree.

Poses are ``(x, y, yaw)``; commands ``(vx, vy, omega)`` are in the robot frame (x forward, y left).
"""
from __future__ import annotations

import math

import numpy as np

from sim.floorplan import WALL_THICKNESS, FloorPlan
from sim.robot import ROBOT_RADIUS

Pose = tuple[float, float, float]
Command = tuple[float, float, float]

MAX_SUBSTEP = 0.05   # m; far below the disc's diameter plus a wall's thickness, so nothing tunnels
BUCKET = 1.0         # m; side of the spatial-hash cells used for single-point queries
_REACH = ROBOT_RADIUS + 0.5   # walls are hashed into every bucket within this distance


def wall_boxes(plan: FloorPlan) -> np.ndarray:
    """(n, 4) array of wall boxes ``x0, y0, x1, y1`` (min corner, max corner), thickness included."""
    return _index(plan).boxes


def wrap_angle(a: float) -> float:
    """``a`` in radians, brought into [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


class _WallIndex:
    """Wall boxes plus a spatial hash, so that a disc query looks at a handful of walls only."""

    def __init__(self, plan: FloorPlan) -> None:
        h = WALL_THICKNESS / 2
        ends: dict[tuple[bool, float, float], int] = {}
        for w in plan.walls:
            for pt in ((w.x0, w.y0), (w.x1, w.y1)):
                ends[(w.y0 == w.y1, *pt)] = ends.get((w.y0 == w.y1, *pt), 0) + 1
        rows = []
        for w in plan.walls:
            horizontal = w.y0 == w.y1
            if horizontal:
                a, b = sorted((w.x0, w.x1))
                ea, eb = (h if ends[(True, t, w.y0)] == 1 else 0.0 for t in (a, b))
                rows.append((a - ea, w.y0 - h, b + eb, w.y0 + h))
            else:
                a, b = sorted((w.y0, w.y1))
                ea, eb = (h if ends[(False, w.x0, t)] == 1 else 0.0 for t in (a, b))
                rows.append((w.x0 - h, a - ea, w.x0 + h, b + eb))
        self.boxes = np.array(rows, dtype=float).reshape(-1, 4)
        self.buckets: dict[tuple[int, int], np.ndarray] = {}
        lists: dict[tuple[int, int], list[int]] = {}
        for k, (x0, y0, x1, y1) in enumerate(self.boxes):
            for i in range(math.floor((x0 - _REACH) / BUCKET), math.floor((x1 + _REACH) / BUCKET) + 1):
                for j in range(math.floor((y0 - _REACH) / BUCKET), math.floor((y1 + _REACH) / BUCKET) + 1):
                    lists.setdefault((i, j), []).append(k)
        self.buckets = {key: self.boxes[v] for key, v in lists.items()}
        self._empty = np.zeros((0, 4))

    def near(self, x: float, y: float) -> np.ndarray:
        """Boxes that may lie within ``_REACH`` of (x, y)."""
        return self.buckets.get((math.floor(x / BUCKET), math.floor(y / BUCKET)), self._empty)


def _index(plan: FloorPlan) -> _WallIndex:
    """The plan's wall index, built once and kept on the plan (FloorPlan is unhashable, so no dict)."""
    idx = plan.__dict__.get("_kinematics_walls")
    if idx is None:
        idx = _WallIndex(plan)
        plan.__dict__["_kinematics_walls"] = idx
    return idx


def _box_distance(boxes: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point to each box, shape (len(x), len(boxes)); 0 inside."""
    dx = np.maximum(np.maximum(boxes[None, :, 0] - x[:, None], 0.0), x[:, None] - boxes[None, :, 2])
    dy = np.maximum(np.maximum(boxes[None, :, 1] - y[:, None], 0.0), y[:, None] - boxes[None, :, 3])
    return np.hypot(dx, dy)


def clearance(plan: FloorPlan, xy: np.ndarray, cap: float = 5.0) -> np.ndarray:
    """Exact distance from each point of ``xy`` (shape (n, 2)) to the nearest wall surface, at most ``cap``.

    Vectorised over points; only walls within ``cap`` of the points' bounding box are looked at.
    """
    pts = np.asarray(xy, dtype=float).reshape(-1, 2)
    out = np.full(len(pts), float(cap))
    if len(pts) == 0:
        return out
    boxes = _index(plan).boxes
    lo, hi = pts.min(axis=0) - cap, pts.max(axis=0) + cap
    keep = (boxes[:, 2] >= lo[0]) & (boxes[:, 0] <= hi[0]) & (boxes[:, 3] >= lo[1]) & (boxes[:, 1] <= hi[1])
    boxes = boxes[keep]
    if len(boxes) == 0:
        return out
    chunk = max(1, 2_000_000 // len(boxes))
    for a in range(0, len(pts), chunk):
        d = _box_distance(boxes, pts[a:a + chunk, 0], pts[a:a + chunk, 1]).min(axis=1)
        out[a:a + chunk] = np.minimum(d, cap)
    return out


def disc_free(plan: FloorPlan, x: float, y: float, radius: float = ROBOT_RADIUS) -> bool:
    """True when a disc of ``radius`` (at most ROBOT_RADIUS + 0.5) centred at (x, y) touches no wall."""
    boxes = _index(plan).near(x, y)
    if len(boxes) == 0:
        return True
    dx = np.maximum(np.maximum(boxes[:, 0] - x, 0.0), x - boxes[:, 2])
    dy = np.maximum(np.maximum(boxes[:, 1] - y, 0.0), y - boxes[:, 3])
    return bool(np.min(dx * dx + dy * dy) >= radius * radius)


def integrate(plan: FloorPlan, pose: Pose, command: Command, dt: float) -> tuple[Pose, bool]:
    """Hold body-frame velocities ``command`` for ``dt`` seconds; return the new pose and whether a wall
    was hit.

    Motion is the exact SE(2) exponential of the twist, cut into substeps of at most MAX_SUBSTEP.  A
    substep that would overlap a wall is replaced by its world-x or world-y part alone (sliding along the
    axis-aligned wall) or, when neither fits, shortened by bisection to the point of contact; turning is
    never blocked (the body is a disc).
    """
    vx, vy, w = (float(c) for c in command)
    x, y, th = (float(p) for p in pose)
    n = max(1, math.ceil(math.hypot(vx, vy) * dt / MAX_SUBSTEP))
    h = dt / n
    collided = False
    for k in range(n):
        a = w * h
        if abs(a) < 1e-9:
            fx, fy = vx * h, vy * h
        else:   # exact displacement of a constant twist over h, in the frame at the substep's start
            s, c = math.sin(a) / w, (1.0 - math.cos(a)) / w
            fx, fy = s * vx - c * vy, c * vx + s * vy
        ct, st = math.cos(th), math.sin(th)
        dx, dy = ct * fx - st * fy, st * fx + ct * fy
        if disc_free(plan, x + dx, y + dy):
            x, y = x + dx, y + dy
        else:
            collided = True
            if abs(dx) > 1e-12 and disc_free(plan, x + dx, y):
                x = x + dx
            elif abs(dy) > 1e-12 and disc_free(plan, x, y + dy):
                y = y + dy
            else:   # blocked: close in on the wall (bisection), so the robot stops at contact
                lo, hi = 0.0, 1.0
                for _ in range(12):
                    mid = (lo + hi) / 2
                    lo, hi = (mid, hi) if disc_free(plan, x + dx * mid, y + dy * mid) else (lo, mid)
                x, y = x + dx * lo, y + dy * lo
                if abs(w) < 1e-9:   # a straight push stays blocked: skip the remaining substeps
                    break
        th = wrap_angle(th + a)
    return (x, y, th), collided
