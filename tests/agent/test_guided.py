"""Guided presentation: a person's tour as directions -> the building's behavioral graph."""
from pathlib import Path

import pytest

from agent.errors import BehavenavError
from agent.ground_truth import behavioral_graph
from agent.graph_score import score_graph
from agent.guided import GraphRecorder, guided_graph, load_tour, parse_statement, tour_of
from sim.floorplan import generate

SAMPLE = Path(__file__).resolve().parents[2] / "transcripts" / "tours" / "seed3_8offices.txt"


def test_sample_tour_gives_the_whole_graph():
    graph, conflicts = load_tour(SAMPLE)
    s = score_graph(graph, behavioral_graph(generate(3, 8)))
    assert conflicts == []
    assert (s["precision"], s["recall"]) == (1.0, 1.0)
    assert s["duplicate_places"] == [] and s["spurious_places"] == []


@pytest.mark.parametrize("seed", [0, 7])
def test_complete_tour_of_any_building(seed):
    truth = behavioral_graph(generate(seed, 16))
    graph, conflicts = guided_graph(tour_of(truth, "O1"))
    s = score_graph(graph, truth)
    assert conflicts == [] and (s["precision"], s["recall"]) == (1.0, 1.0)


def test_statements():
    assert parse_statement("exit the room to your left").behavior == "ool"
    st = parse_statement("follow the corridor to office 2 on the left and office 3 on the right")
    assert st.behavior == "cf" and st.doors == (("O2", "left"), ("O3", "right"))
    assert parse_statement("follow the corridor to hall 1 from the south").arrival == ("hall", "1", "s")
    assert parse_statement("cross the hall and take the exit on the right").behavior == "chr"
    assert parse_statement("cross the hall").behavior == "chs"
    assert parse_statement("go straight through the junction").behavior == "ccc"
    assert parse_statement("enter office 4 on the right").name == "O4"
    assert parse_statement("this is office 5").name == "O5"


def test_a_short_tour_by_hand():
    text = """you are in office 1
    leave the office to the right        # O1 is now on the robot's right
    follow the corridor to office 2 on the right
    enter the office on the right
    this is office 2
    leave the office to the left
    enter office 2 on the left
    """
    g, conflicts = guided_graph(text)
    assert conflicts == []
    assert g.number_of_nodes() == 5 and g.number_of_edges() == 5
    assert g.has_edge("O1", "door-O1-right") and g.edges["O1", "door-O1-right"]["behavior"] == "oor"
    # leaving O2 to the right comes back to the door point it was entered from
    door = next(v for _, v, b in g.out_edges("door-O1-right", data="behavior") if b == "cf")
    assert g.edges[door, "O2"]["behavior"] == "ior"
    assert g.edges["door-O2-left", "O2"]["behavior"] == "iol"


def test_recorder_merges_by_determinism():
    rec = GraphRecorder()
    a = rec.place("J1s", "junction", place="J1s")
    s1 = rec.add(a, "ccl", rec.anonymous("point", "start"))
    d = rec.door({"O4": "left"})
    rec.add(s1, "cf", d)
    b = rec.place("J1e", "junction", place="J1e")
    s2 = rec.add(b, "ccc", rec.anonymous("point", "start"))
    rec.add(s2, "cf", d)                              # one cf predecessor: s2 is s1
    assert rec.resolve(s2) == rec.resolve(s1)
    assert rec.graph.number_of_nodes() == 4 and rec.conflicts == []


@pytest.mark.parametrize("merge_doors", [False, True])
def test_two_named_door_points_before_one_merge_only_when_asked(merge_doors):
    """A cf from a second named door point into one that already follows another: the explorer keeps
    the two apart (the end may be a misrecognised picture), a conflict, not a merge of two offices."""
    rec = GraphRecorder(merge_doors=merge_doors)
    p, q, v = rec.door({"L1": "left"}), rec.door({"L2": "right"}), rec.door({"L3": "left"})
    rec.add(p, "cf", v)
    rec.add(q, "cf", v)
    if merge_doors:
        assert rec.resolve(q) == rec.resolve(p) and rec.conflicts == []
        assert rec.graph.nodes[rec.resolve(p)]["doors"] == {"L1": "left", "L2": "right"}
    else:
        assert rec.resolve(q) == q and rec.resolve(p) == p
        assert rec.graph.has_edge(p, v) and rec.graph.has_edge(q, v)
        assert rec.conflicts == [f"{v} follows both {p} and {q} along the corridor"]


def test_a_corridor_start_is_never_merged_into_a_door_point():
    """A hall exit's corridor start whose cf ends at a door that already follows another door point
    (maybe a wrong edge) stays a start of its own: a conflict, not the hall's exit leading to a door."""
    rec = GraphRecorder()
    d5, d3 = rec.door({"L5": "left"}), rec.door({"L3": "left"})
    rec.add(d5, "cf", d3)
    hall = rec.place("L2", "hall", landmark="L2")
    start = rec.add(hall, "chs", rec.anonymous("point", "start"))
    rec.add(start, "cf", d3)
    assert rec.resolve(start) == start and rec.graph.has_edge(start, d3) and rec.graph.has_edge(d5, d3)
    assert rec.graph.edges[hall, start]["behavior"] == "chs"
    assert rec.conflicts == [f"{d3} follows both {d5} and {start} along the corridor"]
    other = rec.add(rec.place("L9", "hall", landmark="L9"), "chr", rec.anonymous("point", "start"))
    rec.add(other, "cf", d3)                  # a second exit's start: the same start, by determinism
    assert rec.resolve(other) == start


def test_a_cf_end_that_another_point_leads_to_gives_way_to_one_that_none_does():
    """Two ends of one (place, cf): the first kept, unless another point's cf already leads to it and
    none leads to the second (one cf predecessor per decision point breaks either way otherwise)."""
    rec = GraphRecorder()
    x, p, w = rec.door({"L4": "right"}), rec.door({"L3": "right"}), rec.door({"L5": "right"})
    rec.add(x, "cf", w)
    rec.add(p, "cf", w)                        # w follows both x and p
    v = rec.place("L10", "hall", landmark="L10")
    rec.add(p, "cf", v)
    assert rec.graph.has_edge(p, v) and not rec.graph.has_edge(p, w) and rec.graph.has_edge(x, w)
    q = rec.place("L11", "hall", landmark="L11")
    rec.add(x, "cf", q)                        # w follows x alone: the first end stays
    assert rec.graph.has_edge(x, w) and not rec.graph.has_edge(x, q)
    assert sum("leads to both" in c for c in rec.conflicts) == 2


def _facing_point():
    """pre -cf-> P (doors of L1 on the right, L2 on the left) -cf-> nxt, both offices entered and left."""
    rec = GraphRecorder()
    o1, o2 = rec.place("office-L1", "office", landmark="L1"), rec.place("office-L2", "office", landmark="L2")
    pre, p, nxt = rec.door({"L0": "left"}), rec.door({"L2": "left", "L1": "right"}), rec.door({"L3": "left"})
    rec.add(pre, "cf", p)
    rec.add(p, "cf", nxt)
    rec.add(p, "iol", o2)
    rec.add(p, "ior", o1)
    rec.add(o1, "oor", p)
    rec.add(o2, "ool", p)
    return rec, pre, p, nxt


def test_a_point_with_two_doors_far_apart_splits_into_two_in_door_order():
    """L1's door comes first: the cf in goes to its point, the cf out leaves from L2's, each office's
    io and oo go with its own door, and the cf between them is marked same_stop."""
    rec, pre, p, nxt = _facing_point()
    first, second = rec.split(p, {"L1": "right"}, {"L2": "left"})
    g = rec.graph
    assert second == p == "door-L2-left" and first == "door-L1-right"      # the point keeps its own name
    assert g.nodes[first]["doors"] == {"L1": "right"} and g.nodes[second]["doors"] == {"L2": "left"}
    assert sorted(rec.triplets()) == sorted([
        (pre, "cf", first), (first, "cf", second), (second, "cf", nxt), (first, "ior", "office-L1"),
        (second, "iol", "office-L2"), ("office-L1", "oor", first), ("office-L2", "ool", second)])
    assert g.edges[first, second].get("same_stop") and not g.edges[pre, first].get("same_stop")
    # both pictures seen at one stop again: the first point, not a merge back into one
    assert rec.door({"L2": "left", "L1": "right"}) == first and rec.door({"L2": "left"}) == second
    assert g.number_of_nodes() == 6 and rec.conflicts == []


def test_two_points_whose_doors_come_in_the_other_order_are_swapped():
    rec = GraphRecorder()
    pre, p, q, nxt = (rec.door({k: s}) for k, s in (("L0", "left"), ("L1", "left"), ("L2", "right"), ("L3", "left")))
    for u, v in ((pre, p), (p, q), (q, nxt)):
        rec.add(u, "cf", v)
    rec.reorder(p, q)                          # L2's door comes first though L1's picture passed first
    g = rec.graph
    assert sorted(rec.triplets()) == sorted([(pre, "cf", q), (q, "cf", p), (p, "cf", nxt)])
    assert g.edges[q, p].get("same_stop") and not g.edges[pre, q].get("same_stop")
    dup = rec.door({"L5": "left"})             # p's door written again under another picture: merged
    assert rec.merge(dup, p) == dup and g.edges[q, dup].get("same_stop") and g.has_edge(dup, nxt)


@pytest.mark.parametrize("bad, why", [
    ("you are in office 1\nfly to the moon", "cannot parse"),
    ("leave the office to the right", "starts by naming"),
    ("you are in office 1\nfollow the corridor to office 2 on the left", "not in a corridor but in an office"),
    ("you are in office 1\nleave the office to the left\nfollow the corridor to office two on top", "cannot read the doors"),
])
def test_errors_name_the_line(bad, why):
    with pytest.raises(BehavenavError, match=why) as e:
        guided_graph(bad)
    assert "<tour>:" in str(e.value)
