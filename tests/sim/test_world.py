"""The PyBullet world: camera, determinism, collisions, landmarks in view, argument checks."""
import math

import numpy as np
import pytest
from PIL import Image

from agent.errors import BehavenavError
from agent.ground_truth import behavioral_graph
from sim.floorplan import CORRIDOR_WIDTH, WALL_THICKNESS, generate
from sim.robot import ROBOT_RADIUS
from sim.world import World, save_view_png

SEED, OFFICES = 3, 6


@pytest.fixture(scope="module")
def plan():
    return generate(SEED, OFFICES)


@pytest.fixture(scope="module")
def graph(plan):
    return behavioral_graph(plan)


@pytest.fixture(scope="module")
def world(plan):
    with World(plan) as w:
        yield w


def _node_pose(graph, node):
    d = graph.nodes[node]
    return d["x"], d["y"], d["heading"]


def _start(graph):
    return next(n for n, d in graph.nodes(data=True) if d.get("kind") == "point")


def test_camera_shapes_and_dtypes(world, graph):
    world.reset_robot(*_node_pose(graph, _start(graph)))
    rgb, gray = world.camera(), world.camera_gray()
    assert rgb.shape == (120, 160, 3) and rgb.dtype == np.uint8
    assert gray.shape == (120, 160) and gray.dtype == np.uint8
    assert world.camera(rgb=False).shape == (120, 160)
    assert rgb.std() > 10          # a scene, not a blank frame


def test_same_seed_same_image_and_pose_matters(plan, graph):
    pose = _node_pose(graph, _start(graph))
    with World(plan) as a, World(generate(SEED, OFFICES)) as b:   # two private clients side by side
        a.reset_robot(*pose)
        b.reset_robot(*pose)
        first = a.camera()
        assert np.array_equal(first, b.camera())
        a.reset_robot(pose[0], pose[1], pose[2] + math.pi / 2)
        assert not np.array_equal(first, a.camera())
    # closing them left other worlds alone
    with World(plan) as c:
        c.reset_robot(*pose)
        assert np.array_equal(first, c.camera())


def test_fov_changes_the_image(plan, graph):
    pose = _node_pose(graph, _start(graph))
    images = []
    for fov in (50, 100):
        with World(plan, fov_deg=fov) as w:
            w.reset_robot(*pose)
            images.append(w.camera())
    assert np.abs(images[0].astype(int) - images[1].astype(int)).mean() > 5


@pytest.mark.parametrize("kwargs, word", [
    ({"fov_deg": -5}, "fov_deg"), ({"fov_deg": 0}, "fov_deg"), ({"fov_deg": 200}, "fov_deg"),
    ({"fov_deg": "wide"}, "fov_deg"), ({"width": "160"}, "width"), ({"height": 120.0}, "height"),
    ({"width": 0}, "width"), ({"control_dt": 0}, "control_dt"), ({"control_dt": float("nan")}, "control_dt"),
])
def test_bad_arguments_give_clear_errors(plan, kwargs, word):
    with pytest.raises(BehavenavError, match=word):
        World(plan, **kwargs)


def test_world_needs_a_floor_plan():
    with pytest.raises(BehavenavError, match="FloorPlan"):
        World("building")


def test_robot_cannot_be_placed_in_a_wall(world, plan):
    w = plan.walls[0]
    with pytest.raises(BehavenavError, match="wall"):
        world.reset_robot(w.x0, w.y0, 0.0)
    with pytest.raises(BehavenavError, match="finite"):
        world.reset_robot(float("inf"), 0.0, 0.0)


def _side_wall(plan, world):
    """A corridor and an axis position s where its left wall (lateral +1 m) is solid for 1 m around."""
    half = CORRIDOR_WIDTH / 2
    for c in plan.corridors:
        for s in np.arange(c.s0 + 3, c.s1 - 3, 0.5):
            solid = all(world.clearance(*c.point(s + ds, half)) == 0 for ds in (-0.5, 0, 0.5))
            if solid and world.is_free(*c.point(s)):
                return c, float(s)
    raise AssertionError("no solid side wall found")


def _lateral(c, x, y):
    return (y - c.c) if c.axis == "x" else -(x - c.c)


@pytest.mark.parametrize("speed", [0.5, 5.0, 100.0, 1e4])
def test_driving_into_a_wall_stops_before_it_at_any_speed(world, plan, speed):
    c, s = _side_wall(plan, world)
    x, y = c.point(s)
    left = c.heading("r") + math.pi / 2
    world.reset_robot(x, y, left)
    collided = False
    for _ in range(40):
        r = world.step(speed, 0.0, 0.0)
        collided |= r.collided
        if r.collided:
            break
    assert collided
    face = CORRIDOR_WIDTH / 2 - WALL_THICKNESS / 2
    lat = _lateral(c, *r.pose[:2])
    assert face - ROBOT_RADIUS - 0.01 < lat < face - ROBOT_RADIUS + 1e-9   # stopped just before the wall
    assert world.is_free(*r.pose[:2])
    # pushing on does not move it through, and turning away still works
    r2 = world.step(speed, 0.0, 1.0)
    assert r2.collided and lat - 1e-3 <= _lateral(c, *r2.pose[:2]) < face - ROBOT_RADIUS + 1e-9
    assert abs(math.remainder(r2.pose[2] - (left + 1.0 * world.control_dt), 2 * math.pi)) < 1e-9


def test_sideways_velocity_also_collides(world, plan):
    c, s = _side_wall(plan, world)
    world.reset_robot(*c.point(s), c.heading("r"))          # wall on the robot's left
    results = [world.step(0.0, 50.0, 0.0) for _ in range(3)]
    assert any(r.collided for r in results)
    assert _lateral(c, *world.pose()[:2]) < CORRIDOR_WIDTH / 2 - WALL_THICKNESS / 2 - ROBOT_RADIUS + 1e-9


def test_driving_along_a_corridor_does_not_collide(world, graph):
    a, b = max(((a, b) for a, b, beh in graph.edges(data="behavior") if beh == "cf"),
               key=lambda e: math.dist(_node_pose(graph, e[0])[:2], _node_pose(graph, e[1])[:2]))
    (xa, ya, h), (xb, yb, _) = _node_pose(graph, a), _node_pose(graph, b)
    world.reset_robot(xa, ya, h)
    dist = math.dist((xa, ya), (xb, yb))
    steps = int(round(dist / (0.5 * world.control_dt)))
    assert steps >= 20
    assert not any(world.step(0.5, 0.0, 0.0).collided for _ in range(steps))
    assert math.dist(world.pose()[:2], (xb, yb)) < 1e-6


def test_going_through_a_door_into_the_office(world, plan, graph):
    for o in plan.offices:
        d = o.door
        c = plan.corridor(d.corridor)
        world.reset_robot(*c.point(d.s), math.atan2(-d.normal[1], -d.normal[0]))
        assert plan.place_type_at(*world.pose()[:2]) == "corridor"
        results = [world.step(0.5, 0.0, 0.0) for _ in range(50)]     # 2.5 m: through the door, into the room
        assert not any(r.collided for r in results), o.id
        assert plan.place_type_at(*world.pose()[:2]) == "office"
        assert plan.region_at(*world.pose()[:2]) == 2 + plan.offices.index(o)


def _landmark_nodes(plan, graph, lm):
    """Graph nodes from which landmark ``lm`` should be seen: the place itself, or for an office the
    entrance points in front of its door."""
    if lm.place in graph and "heading" in graph.nodes[lm.place]:
        return [lm.place]
    return [u for u, _, beh in graph.in_edges(lm.place, data="behavior") if beh in ("iol", "ior")]


def test_robot_at_a_graph_node_sees_its_landmark(world, plan, graph):
    seen = 0
    for lm in plan.landmarks:
        nodes = _landmark_nodes(plan, graph, lm)
        assert nodes, lm.place
        best = 0
        for node in nodes:
            x, y, heading = _node_pose(graph, node)
            for k in range(8):                      # look around: some heading must show it
                world.reset_robot(x, y, heading + k * math.pi / 4)
                best = max(best, world.visible_landmarks().get(lm.id, 0))
        seen += best >= 30                           # e.g. a 6x5-pixel picture at the least
    assert seen >= 0.9 * len(plan.landmarks), (seen, len(plan.landmarks))


def test_visible_landmarks_are_really_drawn(world, plan, graph):
    """Hiding the pictures changes exactly the pixels the segmentation attributes to them."""
    lm = plan.landmarks[0]
    x, y, heading = _node_pose(graph, _landmark_nodes(plan, graph, lm)[0])
    for k in range(8):
        world.reset_robot(x, y, heading + k * math.pi / 4)
        if world.visible_landmarks().get(lm.id, 0) >= 30:
            break
    with_pictures = world.camera()
    world.set_landmarks_visible(False)
    try:
        without = world.camera()
        assert world.visible_landmarks() == {}
    finally:
        world.set_landmarks_visible(True)
    changed = (with_pictures != without).any(axis=2).sum()
    assert changed >= 30


def test_save_view_png(world, graph, tmp_path):
    world.reset_robot(*_node_pose(graph, _start(graph)))
    path = save_view_png(world, tmp_path / "views" / "v.png")
    img = np.asarray(Image.open(path))
    assert img.shape == (120, 160, 3) and np.array_equal(img, world.camera())
    assert Image.open(save_view_png(world, tmp_path / "big.png", scale=2)).size == (320, 240)
    (tmp_path / "file").write_text("x")
    with pytest.raises(BehavenavError, match="cannot write"):
        save_view_png(world, tmp_path / "file" / "v.png")
    with pytest.raises(BehavenavError, match="scale"):
        save_view_png(world, tmp_path / "x.png", scale=0)


def test_close_is_idempotent(plan):
    w = World(plan)
    w.close()
    w.close()
