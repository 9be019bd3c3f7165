"""The expert driver and the kinematics it runs on: exact motion, walls that stop the disc without
tunnelling, commands within the robot's limits, turning on the spot when the route starts behind."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.expert import HEADING_TOL, POS_TOL, run_expert
from sim.floorplan import WALL_THICKNESS, generate
from sim.kinematics import clearance, disc_free, integrate
from sim.planner import plan_route
from sim.robot import CONTROL_DT, MAX_OMEGA, MAX_VX, MAX_VY, ROBOT_RADIUS
from sim.spline import smooth


@pytest.fixture(scope="module")
def plan():
    return generate(29, 16)


def _corridor_middle(plan):
    """A corridor and an axis position where its left wall (lateral +1 m) runs at least 1.5 m either way."""
    for c in plan.corridors:
        for w in plan.walls:
            if c.axis == "x" and w.y0 == w.y1 == c.c + 1 and abs(w.x1 - w.x0) >= 3:
                return c, (w.x0 + w.x1) / 2
            if c.axis == "y" and w.x0 == w.x1 == c.c - 1 and abs(w.y1 - w.y0) >= 3:
                return c, (w.y0 + w.y1) / 2
    raise AssertionError("no plain corridor wall in this plan")


def test_integrate_is_the_exact_twist(plan):
    c, s = _corridor_middle(plan)
    x, y = c.point(s)
    h = c.heading("r")
    (x1, y1, h1), hit = integrate(plan, (x, y, h), (0.5, 0.0, 0.0), 1.0)
    assert not hit and math.hypot(x1 - x, y1 - y) == pytest.approx(0.5) and h1 == pytest.approx(h)
    # sideways is to the left of the heading
    (x2, y2, _), _ = integrate(plan, (x, y, h), (0.0, 0.2, 0.0), 1.0)
    assert (x2 - x, y2 - y) == pytest.approx((-0.2 * math.sin(h), 0.2 * math.cos(h)))
    # a quarter turn while driving: an arc of radius v / omega ends at (r, r) in the start frame
    v, w = 0.5, math.pi / 4
    (x3, y3, h3), _ = integrate(plan, (x, y, h), (v, 0.0, w), 2.0)
    r = v / w
    local = ((x3 - x) * math.cos(h) + (y3 - y) * math.sin(h), -(x3 - x) * math.sin(h) + (y3 - y) * math.cos(h))
    assert local == pytest.approx((r, r), abs=1e-9)
    assert abs(math.remainder(h3 - h - math.pi / 2, 2 * math.pi)) < 1e-9


def test_walls_stop_the_disc_and_nothing_tunnels(plan):
    c, s = _corridor_middle(plan)
    x, y = c.point(s)
    wall_dir = c.heading("r") + math.pi / 2       # straight at the corridor's side wall
    (x1, y1, _), hit = integrate(plan, (x, y, wall_dir), (20.0, 0.0, 0.0), 1.0)   # 20 m in one call
    assert hit
    gap = float(clearance(plan, np.array([[x1, y1]]))[0])
    assert ROBOT_RADIUS <= gap < ROBOT_RADIUS + 0.06
    assert math.hypot(x1 - x, y1 - y) == pytest.approx(1.0 - WALL_THICKNESS / 2 - ROBOT_RADIUS, abs=0.06)
    assert not disc_free(plan, x1 + 0.1 * math.cos(wall_dir), y1 + 0.1 * math.sin(wall_dir))


def test_blocked_motion_slides_along_the_wall(plan):
    c, s = _corridor_middle(plan)
    x, y = c.point(s, 0.7)                         # just touching the left wall
    h = c.heading("r") + math.pi / 4               # 45 degrees into it
    (x1, y1, _), hit = integrate(plan, (x, y, h), (0.5, 0.0, 0.0), 1.0)
    hx, hy = math.cos(c.heading("r")), math.sin(c.heading("r"))
    assert hit and (x1 - x) * hx + (y1 - y) * hy > 0.3     # it still got along the corridor


def _expert_run(plan, start, goal_xy, goal_heading, seed=0):
    route = smooth(plan, plan_route(plan, start[:2], goal_xy, seed=seed))
    return route, run_expert(plan, start, route, goal_heading=goal_heading)


def test_expert_reaches_goal_within_limits_and_without_touching_walls(plan):
    o = plan.offices[2]
    nx_, ny_ = o.door.normal
    c = plan.corridor(o.door.corridor)
    goal = (o.door.x + nx_ * 1.0 + 1.5 * math.cos(c.heading("r")), o.door.y + ny_ * 1.0 + 1.5 * math.sin(c.heading("r")))
    start = (*o.rect.center, 0.3)
    route, run = _expert_run(plan, start, goal, c.heading("r"))
    assert run.reached and run.collisions == 0
    x, y, h = run.final_pose
    assert math.hypot(x - goal[0], y - goal[1]) < POS_TOL + 1e-9
    assert abs(math.remainder(h - c.heading("r"), 2 * math.pi)) < HEADING_TOL
    cmds = np.array([cmd for _, cmd in run.steps])
    assert (cmds[:, 0] >= 0).all() and (cmds[:, 0] <= MAX_VX + 1e-9).all()
    assert (np.abs(cmds[:, 1]) <= MAX_VY + 1e-9).all() and (np.abs(cmds[:, 2]) <= MAX_OMEGA + 1e-9).all()
    poses = np.array([p[:2] for p, _ in run.steps])
    assert clearance(plan, poses).min() > ROBOT_RADIUS
    # it follows the route: never far from it
    d = np.sqrt(((poses[:, None, :] - route.xy[None, ::4, :]) ** 2).sum(-1)).min(1)
    assert d.max() < 0.15


def test_expert_turns_on_the_spot_when_the_route_starts_behind(plan):
    o = plan.offices[0]
    nx_, ny_ = o.door.normal
    cx, cy = o.rect.center
    start = (cx, cy, math.atan2(-ny_, -nx_))        # facing away from the door
    goal = (o.door.x + nx_ * 1.0, o.door.y + ny_ * 1.0)
    route, run = _expert_run(plan, start, goal, None)
    assert run.reached
    first = [cmd for _, cmd in run.steps[:5]]
    assert all(cmd[0] == 0 and cmd[1] == 0 and abs(cmd[2]) > 0.5 for cmd in first)
    moving = next(i for i, (_, cmd) in enumerate(run.steps) if cmd[0] > 0)
    h = run.steps[moving][0][2]
    assert abs(math.remainder(h - route.heading[0], 2 * math.pi)) < math.radians(60)


def test_replaying_the_commands_reproduces_the_run(plan):
    o = plan.offices[3]
    nx_, ny_ = o.door.normal
    start = (*o.rect.center, -2.0)
    _, run = _expert_run(plan, start, (o.door.x + nx_, o.door.y + ny_), 1.0, seed=4)
    pose = start
    for recorded, cmd in run.steps:
        assert pose == pytest.approx(recorded)
        pose, _ = integrate(plan, pose, cmd, CONTROL_DT)
    assert pose == pytest.approx(run.final_pose)
