"""Pictures written twice are merged into one place in the finished graph and memory."""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from agent.errors import BehavenavError
from agent.perception import LandmarkMemory
from agent.picture_merge import (MIN_COS, agreeing_slots, keys_agreement, merge_pictures, same_pictures,
                                 same_stop_pairs, twice_written)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, np.float32)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _memory() -> LandmarkMemory:
    """L1 (O1's picture), L2 (another office's), L3 (O1's picture written again), L4 and L5 (facing
    doors' pictures on one door point; L5 looks like L1)."""
    mem = LandmarkMemory(detector=object())          # keys only: no network needed
    mem.add_keys("L1", _unit([[1, 0.1, 0, 0], [1, -0.1, 0, 0]]))
    mem.add_keys("L2", _unit([[0, 1, 0, 0]]))
    mem.add_keys("L3", _unit([[1, 0, 0.1, 0]]))
    mem.add_keys("L4", _unit([[0, 0, 0, 1]]))
    mem.add_keys("L5", _unit([[1, 0, 0, 0.2]]))
    return mem


def _graph() -> nx.DiGraph:
    g = nx.DiGraph()
    for p in ("L1", "L2", "L3", "L4"):
        g.add_node(f"office-{p}", kind="office", landmark=p)
    g.add_node("door-L1-right", kind="point", doors={"L1": "right"})
    g.add_node("door-L1-left", kind="point", doors={"L1": "left"})
    g.add_node("door-L2-right", kind="point", doors={"L2": "right"})
    g.add_node("door-L3-left", kind="point", doors={"L3": "left"})
    g.add_node("door-L4-left", kind="point", doors={"L4": "left", "L5": "right"})
    g.add_node("L6", kind="hall", landmark="L6", exits="chl chr")
    for u, b, v in [("office-L1", "oor", "door-L1-right"), ("office-L1", "ool", "door-L1-left"),
                    ("door-L1-right", "cf", "door-L2-right"), ("door-L2-right", "cf", "L6"),
                    ("door-L1-left", "cf", "door-L3-left"),      # the copy: a cf from a door to itself
                    ("door-L3-left", "iol", "office-L3"), ("door-L3-left", "cf", "door-L4-left"),
                    ("door-L4-left", "iol", "office-L4")]:
        g.add_edge(u, v, behavior=b)
    return g


def test_a_picture_written_twice_becomes_one_place_and_its_loop_goes():
    g, mem = _graph(), _memory()
    mem.add_keys("L6", _unit([[1, 0, 0.05, 0]]))     # like L1's, but a hall's picture: never merged with it
    pairs = twice_written(g, mem)
    assert [(k, d) for k, d, _ in pairs] == [("L1", "L3")] and pairs[0][2] > 0.95
    slots = mem.keys_of("L1").shape[0] + mem.keys_of("L3").shape[0]
    out = merge_pictures(g, mem, pairs)
    assert "office-L3" not in out and "door-L3-left" not in out
    edges = {(u, b, v) for u, v, b in out.edges(data="behavior")}
    assert ("door-L1-left", "cf", "door-L1-left") not in edges
    assert {("door-L1-left", "iol", "office-L1"), ("door-L1-left", "cf", "door-L4-left"),
            ("office-L1", "ool", "door-L1-left"), ("door-L4-left", "iol", "office-L4")} <= edges
    assert out.nodes["door-L1-left"]["doors"] == {"L1": "left"}
    assert out.nodes["door-L4-left"]["doors"] == {"L4": "left", "L5": "right"}   # a shared point: untouched
    assert mem.places == ["L1", "L2", "L4", "L5", "L6"] and mem.keys_of("L1").shape[0] == slots
    assert g.has_node("office-L3")                   # the input graph is left as it was


def test_where_a_merged_picture_hangs_goes_with_it():
    """A door point of the dropped name that learned where its picture hangs (``picture_past``) gives
    that to the kept name's door point, unless that one learned it itself."""
    g, mem = _graph(), _memory()
    g.nodes["door-L3-left"]["picture_past"] = {"L3": True}
    out = merge_pictures(g, mem, twice_written(g, mem))
    assert out.nodes["door-L1-left"]["picture_past"] == {"L1": True}
    g, mem = _graph(), _memory()
    g.nodes["door-L1-left"]["picture_past"] = {"L1": False}
    g.nodes["door-L3-left"]["picture_past"] = {"L3": True}
    assert merge_pictures(g, mem, twice_written(g, mem)).nodes["door-L1-left"]["picture_past"] == {"L1": False}
    assert g.nodes["door-L1-left"]["picture_past"] == {"L1": False}     # the input graph untouched


def test_nothing_merges_below_the_cosine_or_across_shared_door_points():
    g, mem = _graph(), _memory()
    assert twice_written(g, mem, min_cos=0.999) == []
    g.nodes["door-L3-left"]["doors"]["L2"] = "right"     # L3 now shares its point with another picture
    assert twice_written(g, mem) == []


def test_one_picture_whose_name_shares_a_door_point_is_listed_not_merged():
    """L5 (at a facing pair's point) has L1's keys: not merged, but listed as the same picture; a hall's
    picture like L1's and a pair below the cosine are not."""
    g, mem = _graph(), _memory()
    mem.add_keys("L6", _unit([[1, 0, 0.05, 0]]))
    out = merge_pictures(g, mem, twice_written(g, mem))
    same = same_pictures(out, mem)
    assert [(a, b) for a, b, _ in same] == [("L1", "L5")] and same[0][2] > 0.9
    assert same_pictures(out, mem, min_cos=0.999) == []


def test_a_slot_that_disagrees_with_its_names_other_slots_does_not_count():
    """One of L7's four views showed something else: without it L7 and L8 are one picture (their
    plain mean says no), and twice_written merges them; two names of two pictures stay apart."""
    mem = LandmarkMemory(detector=object())
    mem.add_keys("L7", _unit([[1, 0.1, 0, 0], [1, 0, 0.1, 0], [1, -0.1, 0, 0], [-1, 0, 0, 0.3]]))
    mem.add_keys("L8", _unit([[1, 0, 0, 0.05], [1, 0.05, 0, 0], [1, 0, -0.05, 0]]))
    mem.add_keys("L9", _unit([[0, 1, 0, 0], [0, 1, 0.1, 0], [0, 1, -0.1, 0]]))
    assert len(agreeing_slots(mem.keys_of("L7"))) == 3 and len(agreeing_slots(mem.keys_of("L8"))) == 3
    assert len(agreeing_slots(mem.keys_of("L7")[:2])) == 2          # too few to tell: all kept
    assert mem.keys_cosine(mem.keys_of("L7"), "L8") < 0.8 <= keys_agreement(mem, "L7", "L8")
    assert keys_agreement(mem, "L7", "L9") < 0.2
    g = nx.DiGraph()
    for p in ("L7", "L8", "L9"):
        g.add_node(f"office-{p}", kind="office", landmark=p)
    assert [(k, d) for k, d, _ in twice_written(g, mem)] == [("L7", "L8")]


def test_memory_merge_names_an_unknown_place():
    mem = _memory()
    with pytest.raises(BehavenavError, match="'L9' is not in this memory"):
        mem.merge("L1", "L9")


def test_names_on_one_side_of_a_same_stop_cf_are_one_picture_at_a_lower_cosine():
    """One stop serves doors on opposite walls only, so two names on one side of a same_stop cf's two
    door points are one door's picture written twice: they pair from SAME_STOP_COS, where keys alone
    need MIN_COS; on a plain cf, or on opposite sides, they do not."""
    mem = LandmarkMemory(detector=object())
    mem.add_keys("L9", _unit([[1, 0, 0, 0]]))
    mem.add_keys("L13", _unit([[1, 1.1, 0, 0]]))             # cosine 0.67: under MIN_COS
    mem.add_keys("L10", _unit([[0, 0, 1, 0]]))              # the facing door's picture
    g = nx.DiGraph()
    for p in ("L9", "L13", "L10"):
        g.add_node(f"office-{p}", kind="office", landmark=p)
    g.add_node("door-L9-right", kind="point", doors={"L9": "right"})
    g.add_node("door-L13-right", kind="point", doors={"L13": "right", "L10": "left"})
    g.add_edge("door-L9-right", "door-L13-right", behavior="cf", same_stop=True)
    assert 0.6 < keys_agreement(mem, "L9", "L13") < MIN_COS
    assert same_stop_pairs(g) == {frozenset(("L9", "L13"))}
    assert [(a, b) for a, b, _ in same_pictures(g, mem)] == [("L9", "L13")]
    assert same_pictures(g, mem, same_stop_cos=0.9) == []
    g.edges["door-L9-right", "door-L13-right"]["same_stop"] = False
    assert same_stop_pairs(g) == set() and same_pictures(g, mem) == []
