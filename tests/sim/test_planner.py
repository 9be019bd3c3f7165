"""Expert routes: clear of the thickened walls, centred in corridors, reproducible, clear errors."""
from __future__ import annotations

import math

import numpy as np
import pytest

from agent.errors import BehavenavError
from agent.ground_truth import behavioral_graph
from sim.floorplan import generate
from sim.kinematics import clearance
from sim.planner import PlanningError, clearance_map, plan_route
from sim.robot import ROBOT_RADIUS
from sim.spline import smooth


@pytest.fixture(scope="module")
def plan():
    return generate(26, 16)


def _office_to_corridor(plan):
    o = plan.offices[0]
    (cx, cy), (nx_, ny_) = o.rect.center, o.door.normal
    return (cx, cy), (o.door.x + nx_ * 1.0, o.door.y + ny_ * 1.0)


def test_clearance_map_is_exact(plan):
    c = plan.corridors[0]
    m = clearance_map(plan, c.point(c.s0 - 2, -3), c.point(c.s0 + 6, 3), res=0.05)
    i = np.arange(m.values.shape[0])
    j = np.arange(m.values.shape[1])
    pts = np.stack(np.meshgrid(m.x0 + (i + 0.5) * m.res, m.y0 + (j + 0.5) * m.res, indexing="ij"), -1)
    exact = np.minimum(clearance(plan, pts.reshape(-1, 2)), 1.0)
    assert np.allclose(exact, m.values.ravel())


def test_routes_and_splines_keep_clear_of_walls(plan):
    g = behavioral_graph(plan)
    pairs = [_office_to_corridor(plan)]
    for u, v, b in list(g.edges(data="behavior"))[:40:4]:
        pairs.append(((g.nodes[u]["x"], g.nodes[u]["y"]), (g.nodes[v]["x"], g.nodes[v]["y"])))
    for k, (a, b) in enumerate(pairs):
        route = plan_route(plan, a, b, seed=k)
        assert route[0] == pytest.approx(a) and route[-1] == pytest.approx(b)
        dense = smooth(plan, route)
        assert dense.min_clearance(plan) >= ROBOT_RADIUS + 0.05, (a, b)
        # straight edges between waypoints are clear too (the planner checks motions, not just states)
        pts = np.concatenate([np.linspace(p, q, 50) for p, q in zip(route[:-1], route[1:])])
        assert clearance(plan, pts).min() > ROBOT_RADIUS


def test_corridor_routes_keep_to_the_middle(plan):
    # from near the left wall to near the left wall 12 m on: the shortest route would hug that wall
    c = max(plan.corridors, key=lambda k: k.s1 - k.s0)
    a, b = c.point(c.s0 + 4, 0.55), c.point(c.s0 + 16, 0.55)
    for seed in range(3):
        path = smooth(plan, plan_route(plan, a, b, seed=seed))
        lat = np.abs([(y - c.c) if c.axis == "x" else (c.c - x) for x, y in path.xy])
        mid = lat[len(lat) // 4: -len(lat) // 4]
        assert mid.max() < 0.35 and mid.mean() < 0.25, seed   # weight=0 (length only) gives 0.55


def test_same_seed_same_route_other_seed_other_route(plan):
    a, b = _office_to_corridor(plan)
    assert plan_route(plan, a, b, seed=5) == plan_route(plan, a, b, seed=5)
    assert plan_route(plan, a, b, seed=5) != plan_route(plan, a, b, seed=6)


def test_goal_in_a_wall_is_a_clear_error(plan):
    w = plan.walls[0]
    a, _ = _office_to_corridor(plan)
    with pytest.raises(PlanningError, match="goal .* from a wall"):
        plan_route(plan, a, (w.x0, w.y0))
    assert issubclass(PlanningError, BehavenavError)


def test_unreachable_goal_is_a_clear_error(plan):
    # a free spot in the solid mass between corridors: valid for the robot, but walled off
    ii, jj = np.nonzero(plan.grid == 0)
    pts = np.stack([plan.origin[0] + (ii + 0.5) * 0.5, plan.origin[1] + (jj + 0.5) * 0.5], 1)
    inside = (pts[:, 0] > plan.bounds.x0 + 2) & (pts[:, 0] < plan.bounds.x1 - 2) \
        & (pts[:, 1] > plan.bounds.y0 + 2) & (pts[:, 1] < plan.bounds.y1 - 2)
    pts = pts[inside]
    walled_off = pts[np.argmax(clearance(plan, pts))]
    a, _ = _office_to_corridor(plan)
    with pytest.raises(PlanningError, match="cannot be reached"):
        plan_route(plan, a, tuple(walled_off))


def test_start_equals_goal_is_a_trivial_route(plan):
    a, _ = _office_to_corridor(plan)
    route = plan_route(plan, a, a)
    assert math.dist(route[0], a) < 1e-9 and math.dist(route[-1], a) < 1e-9


def test_rrt_connect_takes_over_when_rrt_star_is_starved(plan):
    # office to the office across: two 0.9 m doors; 4 RRT* iterations cannot get through them
    g = behavioral_graph(plan)
    a, b = next((u, v) for u, v, beh in g.edges(data="behavior") if beh == "oio")
    start, goal = plan.office(a).rect.center, plan.office(b).rect.center
    route = plan_route(plan, start, goal, seed=1, iterations=1)
    assert route[0] == pytest.approx(start) and route[-1] == pytest.approx(goal)
    pts = np.concatenate([np.linspace(p, q, 50) for p, q in zip(route[:-1], route[1:])])
    assert clearance(plan, pts).min() > ROBOT_RADIUS
    assert route == plan_route(plan, start, goal, seed=1, iterations=1)
