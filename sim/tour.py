"""Guided presentation: write a building's landmark memory from a few views of each picture.

This is setup, like the paper's known landmarks: a person walks the robot past every picture and says
which place it marks.  Here the World renders ``views`` views of each landmark from poses a robot
stands at when it looks at that picture (1.2-2.5 m away, within 30 degrees of its normal, twice that
for the big hall pictures: the distribution the lmpd memory was trained to be written from), and the
picture's box from the segmentation mask picks the key region, as a person pointing at it would.
Issue 7 will later write the same memory by exploring instead.

Which graph place a picture marks is the landmark's ``place`` (``O3``, ``H1s``, ``J2s``); an entrance
``EO3r`` is recognised by the pictures of the offices its doors lead to (see :func:`landmarks_of`).
"""
from __future__ import annotations

import networkx as nx
import numpy as np

from agent.perception import LandmarkDetector, LandmarkMemory
from sim.floorplan import FloorPlan
from sim.world import World

TOUR_VIEWS = 3          # views per picture
MIN_TOUR_PIXELS = 200   # a tour view shows its picture at least this large


def _tour_views(world: World, lm, rng: np.random.Generator, views: int):
    """Up to ``views`` (rgb, box) pairs that show landmark ``lm`` as the most visible picture."""
    from agent.train_perception import _landmark_pose
    plan = world.plan
    body = world.landmark_bodies[lm.id]
    got: list[tuple[np.ndarray, tuple[int, int, int, int]]] = []
    for _ in range(views * 8):
        if len(got) >= views:
            break
        pose = _landmark_pose(plan, lm, rng, (1.2, 2.5), 30.0, 8.0)
        if pose is None:
            break
        world.reset_robot(*pose)
        rgb, seg = world.render()
        mask = seg == body
        if mask.sum() < MIN_TOUR_PIXELS:
            continue
        rows, cols = np.nonzero(mask)
        got.append((rgb, (int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1)))
    return got


def build_memory(world_or_plan: World | FloorPlan, graph: nx.DiGraph | None = None, *,
                 detector: LandmarkDetector | None = None, views: int = TOUR_VIEWS, seed: int = 0) -> LandmarkMemory:
    """The landmark memory of a building from a guided tour of its pictures (deterministic in ``seed``).

    Given a World, the tour uses it and puts the robot back where it was; given a FloorPlan, it builds
    and closes its own World.  ``graph`` is accepted for symmetry with exploration (places not in the
    graph are skipped when it is given)."""
    own = not isinstance(world_or_plan, World)
    world = World(world_or_plan) if own else world_or_plan
    pose = world.pose()
    mem = LandmarkMemory(detector)
    rng = np.random.default_rng([int(seed), 0x70C])
    try:
        for lm in world.plan.landmarks:
            if graph is not None and lm.place not in graph:
                continue
            shots = _tour_views(world, lm, rng, views)
            if shots:
                mem.write(lm.place, np.stack([s[0] for s in shots]), boxes=np.array([s[1] for s in shots]))
    finally:
        if own:
            world.close()
        else:
            world.reset_robot(*pose)
    return mem


def picture_sides(plan: FloorPlan) -> dict[str, int]:
    """What the presenter says about each office picture: +1 if it hangs past the office's door for a
    robot travelling in direction ``r`` along the corridor, -1 if before it.  (A person showing the
    robot the picture says "this one is just after the door of office 3"; the executor uses it to
    stop where an ``io`` can start, see :mod:`agent.executor`.)"""
    out = {}
    by_place = {lm.place: lm for lm in plan.landmarks}
    for o in plan.offices:
        lm = by_place.get(o.id)
        if lm is None:
            continue
        c = plan.corridor(o.door.corridor)
        s_pic = lm.x if c.axis == "x" else lm.y
        out[o.id] = 1 if s_pic > o.door.s else -1
    return out


def landmarks_of(graph: nx.DiGraph, node: str) -> set[str]:
    """The memory places whose pictures mark graph place ``node``: an entrance is marked by the
    pictures of the offices behind its doors, an office, junction arrival or hall mouth by its own."""
    a = graph.nodes[node]
    if a.get("kind") == "point":
        return set(a.get("doors", []))
    return {node}
