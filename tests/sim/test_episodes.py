"""Behavior episodes: samplers that mean what the behavior means, a semantic success predicate, and the
expert's own success rate when its commands are replayed open-loop through sim.kinematics."""
from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from agent.errors import BehavenavError
from agent.ground_truth import behavioral_graph
from agent.vocabulary import BEHAVIORS, SUBGOAL_OF, SUBGOALS
from sim.episodes import demonstrate, edges_of, sample_episode, sample_episodes, success
from sim.floorplan import generate
from sim.kinematics import clearance, integrate
from sim.robot import CONTROL_DT, ROBOT_RADIUS

PLANS = ((26, 16), (29, 16), (42, 16))     # small plans that have an edge of every behavior
PER_PLAN = 3                               # episodes per behavior per plan


@pytest.fixture(scope="module")
def worlds():
    out = []
    for seed, n in PLANS:
        plan = generate(seed, n)
        out.append((plan, behavioral_graph(plan)))
    return out


def _replay(plan, demo):
    """Integrate the recorded commands from the start pose, ignoring the recorded poses."""
    pose, hits = demo.episode.start, 0
    for _, cmd in demo.rollout.steps:
        pose, hit = integrate(plan, pose, cmd, CONTROL_DT)
        hits += hit
    return pose, hits


def test_expert_succeeds_at_every_behavior(worlds):
    tally: Counter = Counter()
    wins: Counter = Counter()
    failures = []
    for plan, g in worlds:
        for b in BEHAVIORS:
            for ep in sample_episodes(plan, b, PER_PLAN, seed=100, graph=g):
                demo = demonstrate(plan, ep, g)
                final, hits = _replay(plan, demo)
                ok = success(b, plan, final, ep.edge, g) and hits == 0 and demo.rollout.reached
                tally[b] += 1
                wins[b] += ok
                if not ok:
                    failures.append((plan.seed, ep, final, hits))
    assert set(tally) == set(BEHAVIORS)
    assert sum(wins.values()) >= 0.99 * sum(tally.values()), failures


def test_episodes_are_reproducible_and_vary_with_the_seed(worlds):
    plan, g = worlds[0]
    for b in BEHAVIORS:
        assert sample_episode(plan, b, 7, g) == sample_episode(plan, b, 7, g)
    starts = {sample_episode(plan, "oor", s, g).start for s in range(10)}
    assert len(starts) == 10
    demo_a = demonstrate(plan, sample_episode(plan, "iol", 3, g), g)
    demo_b = demonstrate(plan, sample_episode(plan, "iol", 3, g), g)
    assert demo_a.route == demo_b.route and demo_a.rollout.steps == demo_b.rollout.steps


def test_episode_fields_match_the_behavior(worlds):
    plan, g = worlds[1]
    for b in BEHAVIORS:
        ep = sample_episode(plan, b, 1, g)
        assert ep.behavior == b and g.edges[ep.edge]["behavior"] == b
        assert ep.subgoal == tuple(float(s == SUBGOAL_OF[b]) for s in SUBGOALS)
        assert sum(ep.subgoal) == 1.0


def test_out_of_office_starts_anywhere_inside_with_any_heading(worlds):
    plan, g = worlds[2]
    eps = sample_episodes(plan, "ool", 40, seed=0, graph=g)
    for ep in eps:
        office = plan.office(ep.edge[0])
        assert plan.region_at(*ep.start[:2]) == 2 + plan.offices.index(office)
        assert clearance(plan, np.array([ep.start[:2]]))[0] >= ROBOT_RADIUS + 0.1
    headings = np.array([ep.start[2] for ep in eps])
    assert np.histogram(headings, bins=4, range=(-math.pi, math.pi))[0].min() > 0


def test_success_is_semantic(worlds):
    plan, g = worlds[0]
    # oor: at the goal facing along the corridor succeeds; facing back, or still in the office, fails
    ep = sample_episode(plan, "oor", 0, g)
    x, y, h = ep.goal
    assert success("oor", plan, ep.goal, ep.edge, g)
    assert not success("oor", plan, (x, y, h + math.pi), ep.edge, g)
    assert not success("oor", plan, (x, y, h + math.radians(60)), ep.edge, g)
    assert not success("oor", plan, ep.start, ep.edge, g)
    # the ool edge of the same office wants the other direction
    other = next(e for e in edges_of(g, "ool") if e[0] == ep.edge[0])
    assert not success("ool", plan, ep.goal, other, g)
    # ior: inside the intended office only
    ep = sample_episode(plan, "ior", 0, g)
    assert success("ior", plan, ep.goal, ep.edge, g)
    assert not success("ior", plan, ep.start, ep.edge, g)
    wrong = next(o for o in plan.offices if o.id != ep.edge[1])
    assert not success("ior", plan, (*wrong.rect.center, 0.0), ep.edge, g)
    # ccl: out in the left corridor; the right corridor does not count
    u = next(a for a, _ in edges_of(g, "ccl") if a in {b for b, _ in edges_of(g, "ccr")})
    left, right = (next(e for e in edges_of(g, b) if e[0] == u) for b in ("ccl", "ccr"))
    ep_l, ep_r = sample_episode(plan, "ccl", 0, g, edge=left), sample_episode(plan, "ccr", 0, g, edge=right)
    assert success("ccl", plan, ep_l.goal, left, g)
    assert not success("ccl", plan, ep_r.goal, left, g)
    assert not success("ccl", plan, ep_l.start, left, g)
    assert not success("ccr", plan, ep_l.goal, right, g)
    # cf: at the next decision point, not half-way there or far beyond
    ep = sample_episode(plan, "cf", 0, g)
    assert success("cf", plan, ep.goal, ep.edge, g)
    assert not success("cf", plan, ep.start, ep.edge, g)


def test_unknown_behavior_lists_the_vocabulary(worlds):
    plan, g = worlds[0]
    with pytest.raises(ValueError, match="known behaviors: ool oor cf"):
        sample_episode(plan, "jump", 0, g)
    with pytest.raises(ValueError, match="unknown behavior 'jump'"):
        success("jump", plan, (0.0, 0.0, 0.0), ("a", "b"), g)


def test_missing_behavior_or_wrong_edge_is_a_clear_error(worlds):
    plan = generate(3, 12)           # this one has no ccc edge
    g = behavioral_graph(plan)
    assert not edges_of(g, "ccc")
    with pytest.raises(BehavenavError, match="no 'ccc' edge"):
        sample_episode(plan, "ccc", 0, g)
    edge = edges_of(g, "oor")[0]
    with pytest.raises(BehavenavError, match="not a 'ool' edge"):
        success("ool", plan, (0.0, 0.0, 0.0), edge, g)


def test_io_starts_cover_where_the_executor_hands_over(worlds):
    """io starts from up to IO_PAST m past the entrance node to IO_BEFORE m before it, lateral and heading
    jitter within bounds; the expert enters the office from the far ends of that range too."""
    from sim.episodes import IO_BEFORE, IO_HEADING, IO_LATERAL, IO_PAST, _along, _node_corridor, _sign
    befores = []
    for plan, g in worlds:
        for b in ("iol", "ior"):
            for ep in sample_episodes(plan, b, 40, seed=7, graph=g):
                c, direction, s_u = _node_corridor(plan, g, ep.edge[0])
                s, lat = _along(c, ep.start[0], ep.start[1])
                befores.append((s_u - s) * _sign(direction))
                assert -IO_PAST - 1e-9 <= befores[-1] <= IO_BEFORE + 1e-9
                assert abs(lat) <= IO_LATERAL + 1e-9
                dh = (ep.start[2] - c.heading(direction) + math.pi) % (2 * math.pi) - math.pi
                assert abs(dh) <= IO_HEADING + 1e-9
    assert min(befores) < 0 < max(befores) and max(befores) > 2.0      # past the door and far before it
    plan, g = worlds[0]
    for k in range(200):                                                # the expert from past the door
        ep = sample_episode(plan, ("iol", "ior")[k % 2], k, g)
        c, direction, s_u = _node_corridor(plan, g, ep.edge[0])
        if (s_u - _along(c, ep.start[0], ep.start[1])[0]) * _sign(direction) < -0.3:
            assert demonstrate(plan, ep, g).success, ep
            break
    else:
        pytest.fail("no io start past the door in 200 draws")


def test_io_window_narrows_the_starts_to_where_the_executor_hands_over(worlds):
    """Evaluation draws io starts from IO_HANDOVER (0-2 m before the door); the default stays the wide
    training range, so training data do not change; a window outside the corridor's reach is an error."""
    from sim.episodes import IO_HANDOVER, _along, _node_corridor, _sign
    plan, g = worlds[0]
    befores = []
    for k in range(60):
        b = ("iol", "ior")[k % 2]
        ep = sample_episode(plan, b, k, g, io_window=IO_HANDOVER)
        c, direction, s_u = _node_corridor(plan, g, ep.edge[0])
        befores.append((s_u - _along(c, ep.start[0], ep.start[1])[0]) * _sign(direction))
        assert ep.edge == sample_episode(plan, b, k, g).edge           # same edge, other start
    assert IO_HANDOVER[0] - 1e-9 <= min(befores) and max(befores) <= IO_HANDOVER[1] + 1e-9
    assert max(befores) - min(befores) > 1.0
    assert sample_episode(plan, "cf", 2, g, io_window=IO_HANDOVER) == sample_episode(plan, "cf", 2, g)
    with pytest.raises(BehavenavError, match="io_window must be"):
        sample_episode(plan, "iol", 0, g, io_window=(2.0, 1.0))


def test_hard_edges_oversample_io_edges_by_facing_or_neighbouring_doors(worlds):
    from sim.episodes import io_hardness
    plan, g = worlds[0]
    # default: edges drawn uniformly, exactly as before hard_edges existed
    edges = edges_of(g, "ior")
    for s in range(20):
        want = edges[int(np.random.default_rng([s, BEHAVIORS.index("ior"), 0]).integers(len(edges)))]
        assert sample_episode(plan, "ior", s, g).edge == want
        assert sample_episode(plan, "ior", s, g, hard_edges=1.0).edge == want
    # other families ignore it
    assert sample_episode(plan, "cf", 3, g, hard_edges=3.0) == sample_episode(plan, "cf", 3, g)
    hard = lambda eps: np.mean([io_hardness(plan, e.edge[1]) for e in eps])
    plain = [sample_episode(plan, b, s, g) for b in ("iol", "ior") for s in range(150)]
    heavy = [sample_episode(plan, b, s, g, hard_edges=3.0) for b in ("iol", "ior") for s in range(150)]
    assert hard(heavy) > hard(plain) + 0.1
    assert heavy == [sample_episode(plan, b, s, g, hard_edges=3.0) for b in ("iol", "ior") for s in range(150)]
    with pytest.raises(BehavenavError, match="hard_edges"):
        sample_episode(plan, "iol", 0, g, hard_edges=0.5)
