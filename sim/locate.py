"""Where the robot really is, in graph places: the scorer's side of a mission, never the executor's.

:func:`true_place` names the graph place of a true pose: the office it stands in (whole body past the
door line, as :func:`sim.episodes.success` counts it), else the nearest corridor/junction/hall place
whose travel direction agrees with the heading (within 90 degrees), else the nearest place at all.
:func:`office_start_pose` draws the pose a mission starts from in an office (anywhere, any heading).
"""
from __future__ import annotations

import math

import networkx as nx
import numpy as np

from sim.floorplan import FloorPlan
from sim.kinematics import Pose


def true_place(plan: FloorPlan, graph: nx.DiGraph, pose: Pose) -> str | None:
    """The graph place the robot at ``pose`` is at (see the module docstring); None inside a wall."""
    from sim.episodes import _in_office
    x, y, yaw = (float(v) for v in pose)
    kind = plan.place_type_at(x, y)
    if kind is None:
        return None
    if kind == "office":
        region = plan.region_at(x, y)
        office = plan.offices[region - 2]
        return office.id if _in_office(plan, office, (x, y, yaw)) else _nearest(graph, x, y, yaw)
    return _nearest(graph, x, y, yaw)


def _nearest(graph: nx.DiGraph, x: float, y: float, yaw: float) -> str | None:
    best, best_any = (math.inf, None), (math.inf, None)
    for n, a in graph.nodes(data=True):
        if a.get("kind") == "office" or "x" not in a:
            continue
        d = math.hypot(a["x"] - x, a["y"] - y)
        if d < best_any[0]:
            best_any = (d, n)
        h = a.get("heading")
        if h is not None and abs((yaw - h + math.pi) % (2 * math.pi) - math.pi) <= math.pi / 2 and d < best[0]:
            best = (d, n)
    return best[1] if best[1] is not None else best_any[1]


def office_start_pose(plan: FloorPlan, office: str, seed: int = 0) -> Pose:
    """A random free pose in ``office`` with any heading (deterministic in ``seed``): missions start
    from anywhere in the room, as the oo behavior is trained and evaluated."""
    from sim.episodes import _office_start
    return _office_start(plan, plan.office(office), np.random.default_rng([int(seed), 0x5A7]))
