"""SimBody shows the executor images and collisions only; the caller keeps the truth; tours and
true places."""
from __future__ import annotations

import numpy as np
import pytest

from agent.observation import Body, Feedback, Observation
from sim.body import SimBody
from sim.floorplan import generate
from agent.ground_truth import behavioral_graph
from sim.locate import office_start_pose, true_place
from sim.world import World


@pytest.fixture(scope="module")
def world():
    plan = generate(5, 6)
    with World(plan) as w:
        yield w


def test_simbody_is_a_body_that_gives_images_and_collisions(world):
    body = SimBody(world)
    assert isinstance(body, Body)
    obs = body.observe()
    assert isinstance(obs, Observation)
    assert obs.rgb.shape == (120, 160, 3) and obs.rgb.dtype == np.uint8
    assert obs.gray.shape == (120, 160) and obs.gray.dtype == np.uint8
    fb = body.act(0.2, 0.0, 0.0)
    assert isinstance(fb, Feedback) and fb.collided in (True, False)
    assert len(body.true_trajectory()) == 2


def test_observation_and_feedback_carry_no_pose():
    assert set(Observation.__dataclass_fields__) == {"rgb", "gray"}
    assert set(Feedback.__dataclass_fields__) == {"collided"}


def test_driving_into_a_wall_is_felt(world):
    o = world.plan.offices[0]
    world.reset_robot(*o.rect.center, 0.0)
    body = SimBody(world)
    hits = [body.act(1.0, 0.0, 0.0).collided for _ in range(40)]
    assert any(hits)


def test_true_place_names_offices_and_corridor_places(world):
    plan = world.plan
    g = behavioral_graph(plan)
    o = plan.offices[1]
    assert true_place(plan, g, office_start_pose(plan, o.id, 3)) == o.id
    n, a = next((n, a) for n, a in g.nodes(data=True) if a.get("kind") == "point")
    assert true_place(plan, g, (a["x"], a["y"], a["heading"])) == n


def test_start_poses_are_free_and_deterministic(world):
    plan = world.plan
    p1, p2 = office_start_pose(plan, "O1", 7), office_start_pose(plan, "O1", 7)
    assert p1 == p2 and world.is_free(p1[0], p1[1])


def test_the_tour_writes_every_picture_and_puts_the_robot_back(world):
    from sim.tour import build_memory
    g = behavioral_graph(world.plan)
    world.reset_robot(*world.plan.offices[0].rect.center, 0.5)
    before = world.pose()
    mem = build_memory(world, g)
    assert world.pose() == before
    assert sorted(mem.places) == sorted(lm.place for lm in world.plan.landmarks)
    assert mem.slots >= len(mem.places)
