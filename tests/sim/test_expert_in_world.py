"""The expert's velocities replayed open-loop in the PyBullet World end each episode where it should.

The World moves by sim.kinematics.integrate, the rule the expert is checked with; this test makes sure
that stays true through the World's own API (reset_robot / step), for every behavior.
"""
from __future__ import annotations

import pytest

from agent.ground_truth import behavioral_graph
from agent.vocabulary import BEHAVIORS
from sim.episodes import demonstrate, sample_episode, success
from sim.floorplan import generate
from sim.world import World


@pytest.fixture(scope="module")
def setup():
    plan = generate(26, 16)          # has an edge of every behavior
    graph = behavioral_graph(plan)
    with World(plan) as world:
        yield plan, graph, world


@pytest.mark.parametrize("behavior", BEHAVIORS)
def test_expert_commands_replayed_in_the_world_succeed(setup, behavior):
    plan, graph, world = setup
    demo = demonstrate(plan, sample_episode(plan, behavior, seed=7, graph=graph), graph)
    world.reset_robot(*demo.episode.start)
    collisions = 0
    for _, cmd in demo.rollout.steps:
        collisions += world.step(*cmd).collided
    assert collisions == 0
    assert success(behavior, plan, world.pose(), demo.episode.edge, graph)
    # and the replay ends where the expert's own rollout ended
    assert world.pose() == pytest.approx(demo.rollout.final_pose, abs=1e-6)
