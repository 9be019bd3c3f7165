"""Completing an explored graph from each corridor's one order of doors (agent.corridor_order)."""
import networkx as nx

from agent.corridor_order import (fill_reverse, infer_known_io, infer_offices, infer_untried_io, mirrors, reach_islands,
                                 repair_skips)
from agent.graph import check_graph


def _corridor(right: list[str], left: list[str], forward: list[tuple[str, str]], back: list[tuple[str, str]]):
    """Offices A, B, ... on the left going forward (``door-X-left``) and on the right coming back
    (``door-X-right``); cf edges as given."""
    g = nx.DiGraph()
    for x in right:
        g.add_node(f"door-{x}-left", kind="point", doors={x: "left"})
        g.add_node(f"office-{x}", kind="office", landmark=x)
    for x in left:
        g.add_node(f"door-{x}-right", kind="point", doors={x: "right"})
    for u, v in forward:
        g.add_edge(f"door-{u}-left", f"door-{v}-left", behavior="cf")
    for u, v in back:
        g.add_edge(f"door-{u}-right", f"door-{v}-right", behavior="cf")
    return g


def _cf(g):
    return sorted((u, v) for u, v, b in g.edges(data="behavior") if b == "cf")


def test_mirrors_pair_the_two_directions_of_each_door():
    g = _corridor("ABC", "AC", [("A", "B"), ("B", "C")], [("C", "A")])
    assert mirrors(g) == {"door-A-left": "door-A-right", "door-A-right": "door-A-left",
                          "door-C-left": "door-C-right", "door-C-right": "door-C-left"}


def test_a_cf_that_skipped_a_door_goes_through_it_as_the_other_direction_says():
    g = _corridor("ABC", "ABC", [("A", "B"), ("B", "C")], [("C", "A")])
    done = repair_skips(g)
    assert done == [("door-C-right", "door-A-right", ["door-C-right", "door-B-right", "door-A-right"])]
    assert ("door-C-right", "door-B-right") in _cf(g) and ("door-B-right", "door-A-right") in _cf(g)
    assert ("door-C-right", "door-A-right") not in _cf(g)
    assert g.edges["door-B-right", "door-A-right"]["inferred"] is True
    check_graph(g)


def test_two_interleaved_skips_become_one_chain():
    # forward A B C D; back: D -> B and C -> A, each skipping one door (the first cf after an oo)
    g = _corridor("ABCD", "ABCD", [("A", "B"), ("B", "C"), ("C", "D")], [("D", "B"), ("C", "A")])
    repair_skips(g)
    back = [(u, v) for u, v in _cf(g) if u.endswith("-right")]
    assert back == [("door-B-right", "door-A-right"), ("door-C-right", "door-B-right"),
                    ("door-D-right", "door-C-right")]


def test_directions_that_order_the_doors_in_contradiction_are_left_alone():
    g = _corridor("ABC", "ABC", [("A", "B"), ("B", "C")], [("C", "B"), ("B", "A"), ("A", "C")])
    g.remove_edge("door-C-right", "door-B-right")
    g.add_edge("door-C-right", "door-A-right", behavior="cf")    # back: C -> A, A -> ... cycle with B
    g.remove_edge("door-A-right", "door-C-right")
    g.add_edge("door-A-right", "door-B-right", behavior="cf")    # A before B coming back: contradicts
    before = _cf(g)
    assert repair_skips(g) == []
    assert _cf(g) == before


def test_a_cf_the_other_direction_implies_is_added_only_where_none_is_known():
    g = _corridor("ABC", "ABC", [("A", "B"), ("B", "C")], [("C", "B")])
    assert fill_reverse(g) == [("door-B-right", "door-A-right")]
    assert g.edges["door-B-right", "door-A-right"]["inferred"] is True
    assert fill_reverse(g) == []                                  # nothing more to add


def test_an_untried_io_enters_the_office_whose_picture_passed_on_that_side():
    g = _corridor("AB", "AB", [("A", "B")], [("B", "A")])
    g.nodes["door-B-left"]["doors"]["Z"] = "right"                # a facing door whose office is unknown
    added = infer_untried_io(g, [("door-A-left", "iol"), ("door-B-left", "ior"), ("door-B-left", "cf"),
                                 ("nowhere", "iol")])
    assert added == [("door-A-left", "iol", "office-A")]
    assert g.edges["door-A-left", "office-A"] == {"behavior": "iol", "inferred": True}
    assert infer_untried_io(g, [("door-A-left", "iol")]) == []    # one io per side


def test_a_tried_io_is_inferred_too_where_one_known_office_passed_on_that_side():
    """infer_known_io needs no untried list: every door point side with one known office and no io that
    way gets one (the io failed there, or the plans to try it did), and nothing else changes."""
    g = _corridor("ABC", "ABC", [("A", "B"), ("B", "C")], [("C", "B"), ("B", "A")])
    g.nodes["door-B-left"]["doors"]["Z"] = "right"                # a facing door whose office is unknown
    g.nodes["door-C-right"]["doors"]["Y"] = "right"               # two offices on one side: which is not known
    g.add_edge("door-A-left", "office-A", behavior="iol")         # already entered
    g.add_edge("door-B-right", "office-B", behavior="iol")        # an edge to that office, the other way: kept
    before = {(u, v): dict(a) for u, v, a in g.edges(data=True)}
    added = infer_known_io(g)
    assert sorted(added) == [("door-A-right", "ior", "office-A"), ("door-B-left", "iol", "office-B"),
                             ("door-C-left", "iol", "office-C")]
    assert all(g.edges[p, o] == {"behavior": b, "inferred": True} for p, b, o in added)
    assert all(g.edges[e] == a for e, a in before.items())
    assert infer_known_io(g) == []


def test_a_point_nothing_reaches_gets_the_cf_the_other_direction_implies():
    """Forward A -> B -> C; back C -> A (wrong: it went past B) and B's back point only left by cf.
    fill_reverse adds nothing (C's back point has a cf out); reach_islands adds C -> B back, as B's
    back point cannot be reached from the start (A's office) otherwise; only once."""
    g = _corridor("ABC", "ABC", [("A", "B"), ("B", "C")], [("C", "A"), ("B", "A")])
    g.add_edge("office-A", "door-A-left", behavior="ool")
    g.add_edge("door-A-left", "office-A", behavior="iol")
    assert fill_reverse(g) == []
    assert reach_islands(g, "office-A") == [("door-C-right", "door-B-right")]
    assert g.edges["door-C-right", "door-B-right"] == {"behavior": "cf", "inferred": True}
    assert reach_islands(g, "office-A") == [] and reach_islands(g, "nowhere") == []


def test_reach_islands_leaves_a_point_the_start_reaches_alone():
    g = _corridor("ABC", "ABC", [("A", "B"), ("B", "C")], [("C", "A"), ("B", "A")])
    g.add_edge("office-A", "door-A-left", behavior="ool")
    g.add_edge("door-A-left", "office-A", behavior="iol")
    g.add_edge("office-A", "door-B-right", behavior="oor")         # a plan gets there: not an island
    assert reach_islands(g, "office-A") == []


def test_reach_islands_takes_the_near_end_of_a_door_pair_split_the_other_way():
    """Forward, B's point also holds Z's door; back, Z's and B's doors have a point each, Z's first
    (Z -> B by cf).  The cf into forward B from A implies one back from B's pair to A: from its last
    point, B's, into A's back point, which nothing else reaches."""
    g = _corridor("AB", "AB", [("A", "B")], [])
    g.nodes["door-B-left"]["doors"]["Z"] = "right"
    g.add_node("door-Z-left", kind="point", doors={"Z": "left"})
    g.add_edge("door-Z-left", "door-B-right", behavior="cf")
    g.add_edge("office-A", "door-A-left", behavior="ool")
    assert reach_islands(g, "office-A") == [("door-B-right", "door-A-right")]


def test_an_office_never_entered_gets_its_node_where_its_picture_passed_both_ways():
    """A's picture passed both ways (left going forward, right coming back) but no office carries it:
    its office is added, entered and left at both points; B's passed one way only, Z's office is
    known under another name (skip), C's office is known: nothing for them."""
    g = _corridor("BC", "C", [("B", "C")], [])
    g.remove_node("office-B")
    for n, doors in (("door-A-left", {"A": "left", "Z": "left"}), ("door-A-right", {"A": "right", "Z": "right"})):
        g.add_node(n, kind="point", doors=doors)
    added = infer_offices(g, skip={"Z"})
    assert added == [("door-A-left", "iol", "office-A"), ("office-A", "ool", "door-A-left"),
                     ("door-A-right", "ior", "office-A"), ("office-A", "oor", "door-A-right")]
    assert g.nodes["office-A"] == {"kind": "office", "landmark": "A"}
    assert all(g.edges[u, v]["inferred"] for u, _, v in added)
    assert "office-B" not in g and "office-Z" not in g
    check_graph(g)
    assert infer_offices(g, skip={"Z"}) == []
