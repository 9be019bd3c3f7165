"""Grounding on the graph: ordinals counted on the positional graph, ends and junctions, names,
ambiguity, and specific errors (see conftest.py for the building)."""
from __future__ import annotations

import networkx as nx
import pytest
from grammar_fixtures import is_walk

from agent.graph import from_node_link, to_node_link
from grammar.ground import GraphIndex, ground
from grammar.parse import parse
from grammar.translate import translate


def plan_of(graph, start, text):
    out = translate(text, graph, start)
    assert out["error"] is None, out["error"]
    assert is_walk(graph, start, out["plan"])
    return [b for _, b, _ in out["plan"]], out["goal"]


def test_ordinals_count_doors_on_that_side(building):
    assert plan_of(building, "O1", "exit the office, turn right and enter the second door on the left") == \
        (["oor", "cf", "cf", "iol"], "O3")
    assert plan_of(building, "O1", "exit right and enter the first door on the left")[1] == "O2"
    # the door just left does not count: O1's own door is at EO1r
    assert plan_of(building, "O1", "exit right and enter the first door on the right")[1] == "O4"


def test_doors_passed_shift_the_count(building):
    assert plan_of(building, "O1", "exit right, walk down the corridor past one door and enter the "
                                   "next door on the left")[1] == "O3"


def test_until_the_end_and_at_the_intersection_use_junctions(building):
    behaviors, goal = plan_of(building, "O1", "go out, turn right, follow the corridor until the end "
                                              "and turn left, then take the first door on the right")
    assert behaviors == ["oor", "cf", "cf", "cf", "ccl", "cf", "ior"] and goal == "O6"
    assert plan_of(building, "O1", "exit right, at the intersection turn right and enter the second "
                                   "door on the left")[1] == "O12"


def test_halls_crossed_straight_or_turning(building):
    assert plan_of(building, "O1", "exit right, turn left at the junction and go through hall 1, "
                                   "enter the first door on the right")[1] == "O7"
    behaviors, goal = plan_of(building, "O1", "exit right, turn left at the end of the hall, cross the hall "
                                              "and take the corridor on the left, enter the first door on the left")
    assert "chl" in behaviors and goal == "O8"


def test_names_labels_and_kinds(building):
    assert plan_of(building, "O1", "exit right, turn left at the intersection, the kitchen is the first "
                                   "door on the left")[1] == "O5"
    assert plan_of(building, "O1", "go to the bathroom")[1] == "O10"
    for text in ("go to office 9", "Office-9", "to O9"):
        behaviors, goal = plan_of(building, "O1", text)
        assert goal == "O9"
        assert len(behaviors) == nx.shortest_path_length(building, "O1", "O9")


def test_the_room_directly_across(building):
    assert plan_of(building, "O3", "go into the room directly across") == (["oio"], "O4")
    assert plan_of(building, "O3", "exit the office and enter the door across the corridor") == (["oio"], "O4")


def test_ambiguous_directions_take_the_shortest_and_say_so(building):
    out = translate("exit right and enter the office on the left", building, "O1")
    assert out["goal"] == "O2" and out["ambiguous"] is True
    assert any("O3" in note for note in out["notes"])
    assert translate("exit right and enter the second door on the left", building, "O1")["ambiguous"] is False


def test_unknown_place_is_a_specific_error(building):
    out = translate("exit left and go to office 99", building, "O1")
    assert out["plan"] == [] and out["goal"] is None
    assert "unknown place 'office 99'" in out["error"] and "Office-1" in out["error"]


def test_impossible_exit_is_an_error_not_a_plan(building):
    out = translate("exit to the right", building, "O2")
    assert out["plan"] == [] and "O2 has no door to the right" in out["error"]
    # a kind of place ("the office") does not excuse it either; only a name that picks one place does
    out = translate("exit to the right and enter the office on the left", building, "O2")
    assert out["plan"] == [] and "O2 has no door to the right" in out["error"]
    out = translate("exit to the right and go into office 3", building, "O2")
    assert out["goal"] == "O3" and out["error"] is None and "no door to the right" in " ".join(out["notes"])


def test_impossible_turn_names_the_phrase_and_the_node(building):
    out = translate("exit right, turn right at the intersection, then turn right again and enter the "
                    "first door", building, "O1")
    assert out["plan"] == []
    assert "could not follow 'turn right again' from C3r" in out["error"]


def test_empty_input_is_an_error(building):
    for text in ("", "   ", "\t"):
        out = translate(text, building, "O1")
        assert out["plan"] == [] and "empty" in out["error"]


def test_a_walk_may_stop_in_a_corridor(building):
    out = translate("exit the office and take a left", building, "O1")
    assert out["plan"] == [["O1", "ool", "EO1l"]] and out["goal"] == "EO1l" and out["error"] is None


def test_grounding_is_structural_not_by_id_spelling(building):
    """Renaming every node (ids no longer say what they are) changes nothing but the names."""
    mapping = {n: f"n{i}" for i, n in enumerate(sorted(building.nodes))}
    renamed = nx.relabel_nodes(building, mapping)
    text = "exit right, at the intersection turn right and enter the second door on the left"
    a = translate(text, building, "O1")
    b = translate(text, renamed, mapping["O1"])
    assert [[mapping[u], x, mapping[v]] for u, x, v in a["plan"]] == b["plan"]


def test_ground_reports_what_it_did(building):
    found = ground(parse("exit right and enter the second door on the left"), GraphIndex(building), "O1")
    assert found.goal == "O3" and not found.skipped and not found.unasked
    assert [t["how"] for t in found.trace] == ["followed", "followed"]


def test_node_link_round_trip_grounds_the_same(building):
    again = from_node_link(to_node_link(building))
    text = "go out, turn right, then take the second left"
    assert translate(text, again, "O1")["plan"] == translate(text, building, "O1")["plan"]


@pytest.mark.parametrize("seed", [0, 1])
def test_generated_buildings_destinations_plan_shortest(seed):
    """On our own generated buildings (if the generator is importable): every office by name."""
    floorplan = pytest.importorskip("sim.floorplan")
    ground_truth = pytest.importorskip("agent.ground_truth")
    graph = ground_truth.behavioral_graph(floorplan.generate(seed=seed, offices=8))
    gi = GraphIndex(graph)
    offices = sorted(n for n, k in graph.nodes(data="kind") if k == "office")
    start = offices[0]
    for office in offices[1:]:
        number = graph.nodes[office]["name"].split("-")[-1]
        out = translate(f"go to office {number}", gi, start)
        assert out["goal"] == office, out
        assert is_walk(graph, start, out["plan"])
        if nx.has_path(graph, start, office):
            assert len(out["plan"]) == nx.shortest_path_length(graph, start, office)


def test_a_named_destination_the_words_miss_gets_the_shortest_way_there(building):
    """'the third door on the left' after the junction is not Office-9 (that is in hall 1's far
    corridor): the name wins, the plan is the shortest walk to it, and a note says so."""
    out = translate("exit right, turn left at the intersection and take the third door on the left "
                    "into office 9", building, "O1")
    assert out["error"] is None and out["goal"] == "O9"
    assert is_walk(building, "O1", out["plan"])
    assert len(out["plan"]) == nx.shortest_path_length(building, "O1", "O9")
    assert any("took the shortest way" in note for note in out["notes"])


def test_a_turn_after_entering_is_not_a_way_out_again(building):
    """'... enter office 3, it is on your left' must not leave office 3 again to the right."""
    behaviors, goal = plan_of(building, "O1", "exit right and enter the second door on the left. "
                                              "Turn right, you are there")
    assert goal == "O3" and behaviors[-1] == "iol"


def test_a_door_placed_by_a_landmark_is_further_along(building):
    """The graph has no sofa; a door placed by one is the last of the row before the junction
    (O3 of O2, O3 on the left), where the uncounted 'door on the left' is the nearest (O2)."""
    assert plan_of(building, "O1", "exit right and enter the door on the left")[1] == "O2"
    assert plan_of(building, "O1", "exit right and enter the door on the left after the sofa") == \
        (["oor", "cf", "cf", "iol"], "O3")
    assert plan_of(building, "O1", "exit right. walk until you pass the plant. enter the next door "
                                   "on the left")[1] == "O3"
    # an explicit count is still counted from here
    assert plan_of(building, "O1", "exit right and enter the first door on the left after the sofa")[1] == "O2"


def test_no_detour_through_a_room(building):
    """Read phrase by phrase, 'exit ... walk across ... the door in front of you' goes O3-O4-O3-O4;
    nobody describes that: the plan is the shortest way to where the words end."""
    out = translate("Exit the office. Walk across the hall. The door will be directly in front of you.",
                    building, "O3")
    assert out["plan"] == [["O3", "oio", "O4"]] and out["goal"] == "O4"
    assert any("shortest way" in note for note in out["notes"])


def test_across_the_hall_from_a_room_is_the_door_opposite():
    """People call a corridor a hall: 'exit, walk straight across the hall, enter the office' from A
    is the office facing A (B), not an office past a real hall crossing (C)."""
    g = nx.DiGraph()
    for u, b, v in [("A", "oio", "B"), ("B", "oio", "A"), ("A", "oor", "P1"), ("P1", "cf", "P2"),
                    ("P2", "chs", "P3"), ("P3", "cf", "P4"), ("P4", "iol", "C")]:
        g.add_edge(u, v, behavior=b)
    for n in g.nodes:
        g.nodes[n].update(kind="office", name=f"Office-{n}") if len(n) == 1 else g.nodes[n].update(kind="point")
    out = translate("Exit the office, walk straight across the hall, enter the office.", g, "A")
    assert out["plan"] == [["A", "oio", "B"]], out


def test_following_the_corridor_round_a_corner_with_a_door():
    """'follow the hallway' goes round a corner with one way on even where a door opens there."""
    g = nx.DiGraph()
    for u, b, v in [("A", "oor", "P1"), ("P1", "cf", "P2"), ("P2", "iol", "D"), ("P2", "ccr", "Q1"),
                    ("Q1", "cf", "Q2"), ("Q2", "ior", "E")]:
        g.add_edge(u, v, behavior=b)
    for n in g.nodes:
        g.nodes[n].update(kind="office", name=f"Office-{n}") if len(n) == 1 else g.nodes[n].update(kind="point")
    assert plan_of(g, "A", "Exit right, and follow the hallway. Enter the first door on the right.") == \
        (["oor", "cf", "ccr", "cf", "ior"], "E")


def test_the_door_beside_a_landmark_on_the_wall_ahead():
    """At a T where the bed stands on the wall ahead, 'the door to the right of the bed' is round
    the corner to the right and at once on the left (ccr iol); 'to the left of' mirrors it."""
    g = nx.DiGraph()
    for u, b, v in [("A", "oor", "P1"), ("P1", "cf", "P2"), ("P2", "ccr", "Q1"), ("Q1", "iol", "D"),
                    ("P2", "ccl", "R1"), ("R1", "ior", "E"), ("Q1", "cf", "Q2"), ("Q2", "ior", "F")]:
        g.add_edge(u, v, behavior=b)
    for n in g.nodes:
        g.nodes[n].update(kind="office", name=f"Office-{n}") if len(n) == 1 else g.nodes[n].update(kind="point")
    assert plan_of(g, "A", "Exit the office and go right. At the end of the hall is a bed. "
                           "Enter the door to the right of the bed.") == (["oor", "cf", "ccr", "iol"], "D")
    assert plan_of(g, "A", "exit right, enter the door to the left of the table")[1] == "E"
    assert plan_of(g, "A", "exit right, turn right and enter the office just on the right side of the bed")[1] == "D"


def test_past_the_open_area_until_it_ends():
    """'continue past the open area until it ends and make a left' crosses the hall first: the left
    is at the corridor's end (D), not into the hall's left-hand corridor (E)."""
    g = nx.DiGraph()
    for u, b, v in [("A", "oor", "P1"), ("P1", "cf", "H"), ("H", "chs", "Q1"), ("H", "chl", "T1"),
                    ("T1", "ior", "E"), ("Q1", "cf", "Q2"), ("Q2", "ccl", "R1"), ("Q2", "ccr", "S1"),
                    ("R1", "ior", "D")]:
        g.add_edge(u, v, behavior=b)
    for n in g.nodes:
        g.nodes[n].update(kind="office", name=f"Office-{n}") if len(n) == 1 else g.nodes[n].update(kind="point")
    g.nodes["H"].update(kind="hall", name="Hall-0")
    text = "Leave office and make a right. Continue down corridor past the open area until it ends and make a left. " \
           "Enter the first door on the right."
    assert plan_of(g, "A", text) == (["oor", "cf", "chs", "cf", "ccl", "ior"], "D")
