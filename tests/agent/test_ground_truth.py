"""The ground-truth behavioral graph agrees with the floor plan it was extracted from."""
from __future__ import annotations

import math

import networkx as nx
import pytest

from agent.graph import check_graph, graphs_equal, triplets
from agent.ground_truth import MERGE_DISTANCE, behavioral_graph, summary
from agent.vocabulary import BEHAVIORS
from sim.floorplan import CORRIDOR_WIDTH, FloorPlan, generate

EPS = 1e-6
CASES = [(s, 16) for s in range(6)] + [(7, 40), (11, 120)]


@pytest.fixture(scope="module", params=CASES, ids=[f"seed{s}-{n}offices" for s, n in CASES])
def case(request) -> tuple[FloorPlan, nx.DiGraph]:
    seed, n = request.param
    plan = generate(seed, offices=n)
    return plan, behavioral_graph(plan)


def _xy(g, n) -> tuple[float, float]:
    return (g.nodes[n]["x"], g.nodes[n]["y"])


def _unit(heading: float) -> tuple[float, float]:
    return (math.cos(heading), math.sin(heading))


def _cross(a, b) -> float:
    return a[0] * b[1] - a[1] * b[0]


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1]


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def _edges(g, behavior):
    return [(u, v) for u, v, b in g.edges(data="behavior") if b == behavior]


def _on_corridor(plan, c, p) -> bool:
    lateral = (p[1] - c.c) if c.axis == "x" else (p[0] - c.c)
    along = p[0] if c.axis == "x" else p[1]
    return abs(lateral) < EPS and c.s0 - EPS <= along <= c.s1 + EPS


# ---------------------------------------------------------------------------------------- structure

def test_strongly_connected(case):
    _, g = case
    assert nx.is_strongly_connected(g), (
        f"{nx.number_strongly_connected_components(g)} strongly connected components")


def test_deterministic_behaviors_and_known_vocabulary(case):
    _, g = case
    check_graph(g)   # raises if a node has one behavior leading to two places
    out: dict[tuple[str, str], str] = {}
    for u, v, b in g.edges(data="behavior"):
        assert b in BEHAVIORS
        assert out.setdefault((u, b), v) == v


def test_extraction_is_deterministic():
    a, b = behavioral_graph(generate(4)), behavioral_graph(generate(4))
    assert graphs_equal(a, b)
    assert triplets(a) == triplets(b)


def test_every_office_is_a_node_with_one_way_in_and_out_per_side(case):
    plan, g = case
    for o in plan.offices:
        assert g.nodes[o.id]["kind"] == "office"
        assert (g.nodes[o.id]["x"], g.nodes[o.id]["y"]) == o.rect.center
        ins = sorted(g.edges[u, o.id]["behavior"] for u in g.predecessors(o.id))
        outs = sorted(g.edges[o.id, v]["behavior"] for v in g.successors(o.id))
        assert [b for b in ins if b != "oio"] == ["iol", "ior"], f"{o.id} entered by {ins}"
        assert [b for b in outs if b != "oio"] == ["ool", "oor"], f"{o.id} left by {outs}"


def test_every_behavior_appears_in_twenty_random_maps():
    seen: set[str] = set()
    for seed in range(20):
        seen |= {b for b, n in summary(behavioral_graph(generate(seed))).items() if n}
    assert seen == set(BEHAVIORS), f"never generated: {sorted(set(BEHAVIORS) - seen)}"


def test_summary_counts_every_edge(case):
    _, g = case
    counts = summary(g)
    assert list(counts) == list(BEHAVIORS)
    assert sum(counts.values()) == g.number_of_edges()


# ---------------------------------------------------------------------------------------- geometry

def test_entering_an_office_turns_the_right_way(case):
    """ior: the office lies right of the direction of travel; iol: left."""
    _, g = case
    for behavior, sign in (("ior", -1), ("iol", +1)):
        for u, v in _edges(g, behavior):
            assert g.nodes[v]["kind"] == "office"
            side = _cross(_unit(g.nodes[u]["heading"]), _sub(_xy(g, v), _xy(g, u)))
            assert side * sign > 0, f"{u} {behavior} {v}: office is on the other side (cross={side:.2f})"


def test_leaving_an_office_reaches_its_own_door_turning_the_right_way(case):
    plan, g = case
    for behavior in ("ool", "oor"):
        for o_id, e in _edges(g, behavior):
            o = plan.office(o_id)
            d = o.door
            attrs = g.nodes[e]
            assert attrs["kind"] == "point" and o_id in attrs["doors"]
            assert attrs["corridor"] == d.corridor
            assert abs(attrs["s"] - d.s) < MERGE_DISTANCE
            # the entrance point is on the corridor's centre line, straight out of the door
            out = _sub(_xy(g, e), (d.x, d.y))
            assert abs(_dot(out, d.normal) - CORRIDOR_WIDTH / 2) < EPS
            assert abs(_cross(d.normal, out)) < MERGE_DISTANCE
            # turning left of the outward normal means heading along the normal's left
            turn = _cross(d.normal, _unit(attrs["heading"]))
            if behavior == "ool":
                assert turn > 0.5, f"{o_id} ool {e}: that is a right turn"
            else:
                assert turn < -0.5, f"{o_id} oor {e}: that is a left turn"


def test_corridor_follow_goes_forward_along_one_corridor(case):
    plan, g = case
    lane_nodes = [n for n, a in g.nodes(data=True) if "heading" in a]
    for u, v in _edges(g, "cf"):
        h = _unit(g.nodes[u]["heading"])
        step = _sub(_xy(g, v), _xy(g, u))
        assert _dot(h, step) > 0, f"{u} cf {v} goes backwards"
        assert abs(_cross(h, step)) < EPS, f"{u} cf {v} leaves the centre line"
        assert abs(g.nodes[u]["heading"] - g.nodes[v]["heading"]) < EPS, f"{u} cf {v} changes heading"
        assert any(_on_corridor(plan, c, _xy(g, u)) and _on_corridor(plan, c, _xy(g, v)) for c in plan.corridors), \
            f"{u} cf {v}: no corridor holds both"
        # positional: cf joins *successive* decision points, nothing of the same lane in between
        length = _dot(h, step)
        for w in lane_nodes:
            if w in (u, v) or abs(g.nodes[w]["heading"] - g.nodes[u]["heading"]) > EPS:
                continue
            rel = _sub(_xy(g, w), _xy(g, u))
            assert not (abs(_cross(h, rel)) < EPS and EPS < _dot(h, rel) < length - EPS), \
                f"{u} cf {v} skips {w}"


@pytest.mark.parametrize("prefix", ["cc", "ch"])
def test_turns_at_junctions_and_halls(case, prefix):
    plan, g = case
    straight = "ccc" if prefix == "cc" else "chs"
    kind = "junction" if prefix == "cc" else "hall"
    n_turns = 0
    for behavior in (straight, prefix + "l", prefix + "r"):
        for u, v in _edges(g, behavior):
            n_turns += 1
            assert g.nodes[u]["kind"] == kind
            assert g.nodes[v]["kind"] == "point" and "corridor" in g.nodes[v]
            h_in = _unit(g.nodes[u]["heading"])
            h_out = _unit(g.nodes[v]["heading"])
            rel = _sub(_xy(g, v), _xy(g, u))
            turn, along = _cross(h_in, h_out), _dot(h_in, h_out)
            if behavior == straight:
                assert along > 0.99 and _dot(h_in, rel) > 0 and abs(_cross(h_in, rel)) < EPS, f"{u} {behavior} {v}"
            elif behavior.endswith("l"):
                assert turn > 0.99 and _cross(h_in, rel) > 0, f"{u} {behavior} {v} is not a left turn"
            else:
                assert turn < -0.99 and _cross(h_in, rel) < 0, f"{u} {behavior} {v} is not a right turn"
            # the new corridor starts right there, not somewhere down the building
            assert math.hypot(*rel) < 2 * (CORRIDOR_WIDTH + 8.0)
    if prefix == "ch" and plan.halls:
        assert n_turns > 0


def test_oio_only_between_facing_doors(case):
    plan, g = case
    facing = set()
    for a in plan.offices:
        for b in plan.offices:
            if a is b or a.door.corridor != b.door.corridor:
                continue
            ahead = (a.door.x + a.door.normal[0] * CORRIDOR_WIDTH, a.door.y + a.door.normal[1] * CORRIDOR_WIDTH)
            if ahead == (b.door.x, b.door.y) and b.door.normal == (-a.door.normal[0], -a.door.normal[1]):
                facing.add((a.id, b.id))
    assert set(_edges(g, "oio")) == facing


def test_oio_appears_for_facing_doors_somewhere():
    g = behavioral_graph(generate(11, offices=120))
    assert _edges(g, "oio"), "120 offices and not one pair of facing doors"


def _lanes(plan, g):
    """(corridor id, direction) -> the nodes of that lane in cf order, starting at its first node."""
    lanes = {}
    for n, a in g.nodes(data=True):
        if a.get("kind") != "point":
            continue
        preds = [p for p in g.predecessors(n) if g.edges[p, n]["behavior"] == "cf"]
        if preds:
            continue
        chain = [n]
        while True:
            nxt = [v for v in g.successors(chain[-1]) if g.edges[chain[-1], v]["behavior"] == "cf"]
            assert len(nxt) <= 1
            if not nxt:
                break
            chain.append(nxt[0])
        lanes[(a["corridor"], a["direction"])] = chain
    return lanes


def test_kth_door_on_the_right_is_the_kth_ior(case):
    """Counting ``ior`` (``iol``) branches along cf from a lane's first node gives the offices on the right
    (left) of that corridor, ordered by distance along it."""
    plan, g = case
    lanes = _lanes(plan, g)
    has_offices = {o.door.corridor for o in plan.offices}
    assert set(lanes) == {(c.id, d) for c in plan.corridors for d, origin in (("r", 0), ("l", 1))
                          if c.id in has_offices or c.ends[origin][0] != "dead_end"}
    for (cid, direction), chain in lanes.items():
        c = plan.corridor(cid)
        h = _unit(c.heading(direction))
        start = _xy(g, chain[0])
        assert abs(g.nodes[chain[0]]["heading"] - c.heading(direction)) < EPS
        for behavior, sign in (("ior", -1), ("iol", +1)):
            met = [v for n in chain for v in g.successors(n) if g.edges[n, v]["behavior"] == behavior]
            side = [o for o in plan.offices
                    if o.door.corridor == cid and _cross(h, _sub(o.rect.center, start)) * sign > 0]
            expected = [o.id for o in sorted(side, key=lambda o: _dot(h, _sub((o.door.x, o.door.y), start)))]
            assert met == expected, f"{cid}{direction}: {behavior} met {met}, offices on that side {expected}"
