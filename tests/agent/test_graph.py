"""Graph files: node-link JSON and triplet text round trips, the shared maps, and clear errors."""
from __future__ import annotations

import json
import os
from pathlib import Path

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.errors import BehavenavError
from agent.graph import (check_graph, cut_off_offices, format_triplet, from_node_link, from_triplets, graphs_equal,
                         kind_from_id, load_graph, parse_triplet_text, save_graph, to_triplet_text, triplets)
from agent.ground_truth import behavioral_graph
from agent.vocabulary import BEHAVIORS
from sim.floorplan import generate

REPO = Path(__file__).resolve().parents[2]
# in CI the repository is cloned with shared/ beside it; here it may also be a folder inside the checkout
SHARED = next((p for p in (REPO / ".." / "shared", REPO / "shared") if p.is_dir()), REPO / ".." / "shared")
MAPS = SHARED / "data" / "zang" / "maps"
needs_maps = pytest.mark.skipif(not (MAPS / "map1.json").is_file(),
                                reason=f"shared maps not found at {MAPS} (clone shared/ beside the repository)")


def _small() -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_node("O1", kind="office", name="Office-1", x=1.5, y=2.0)
    g.add_node("C1r", kind="point", heading=0.0, doors=["O1"])
    g.add_node("H1s", kind="hall")
    g.add_edge("O1", "C1r", behavior="oor")
    g.add_edge("C1r", "O1", behavior="iol")
    g.add_edge("C1r", "H1s", behavior="cf")
    return g


# ---------------------------------------------------------------------------------------- round trips

@pytest.mark.parametrize("seed,offices", [(0, 16), (3, 16), (9, 120)])
def test_json_round_trip_of_ground_truth_is_equal(tmp_path, seed, offices):
    g = behavioral_graph(generate(seed, offices=offices))
    path = tmp_path / "g.json"
    save_graph(g, path)
    back = load_graph(path)
    assert graphs_equal(g, back)
    assert back.nodes["O1"]["kind"] == "office"
    # and it is the interchange format the architecture names
    data = json.loads(path.read_text())
    assert data["directed"] is True and "links" in data


def test_json_round_trip_small(tmp_path):
    g = _small()
    save_graph(g, tmp_path / "s.json")
    assert graphs_equal(g, load_graph(tmp_path / "s.json"))


def test_the_same_picture_pairs_of_an_explored_graph_survive_json(tmp_path):
    g = _small()
    g.graph["same_picture"] = [["L1", "L5"]]
    save_graph(g, tmp_path / "s.json")
    assert load_graph(tmp_path / "s.json").graph["same_picture"] == [["L1", "L5"]]


def test_where_a_learned_door_points_pictures_hang_survives_json(tmp_path):
    g = _small()
    node = next(iter(g.nodes))
    g.nodes[node]["picture_past"] = {"L1": True, "L2": False}
    save_graph(g, tmp_path / "p.json")
    assert load_graph(tmp_path / "p.json").nodes[node]["picture_past"] == {"L1": True, "L2": False}


def test_graphs_equal_notices_differences():
    a, b = _small(), _small()
    assert graphs_equal(a, b)
    b.nodes["O1"]["x"] = 9.0
    assert not graphs_equal(a, b)
    c = _small()
    c.edges["C1r", "H1s"]["behavior"] = "ccc"
    assert not graphs_equal(a, c)


@pytest.mark.parametrize("suffix", [".txt", ".triplets", ""])
def test_triplet_text_round_trip(tmp_path, suffix):
    g = behavioral_graph(generate(5))
    path = tmp_path / f"g{suffix}"
    save_graph(g, path)
    assert path.read_text().startswith("#")
    back = load_graph(path)
    assert triplets(back) == triplets(g)
    for node, kind in back.nodes(data="kind"):
        assert kind == kind_from_id(node)
    assert back.nodes["O1"]["kind"] == "office" and back.nodes["EO1r" if "EO1r" in back else "EO1l"]["kind"] == "point"


def test_triplet_text_accepts_the_papers_notation_and_comments():
    text = "# a route\n<O1 | oor | C1r>\n\n  C1r cf H1s   # then the hall\n"
    g = parse_triplet_text(text)
    assert triplets(g) == [("C1r", "cf", "H1s"), ("O1", "oor", "C1r")]
    assert parse_triplet_text(format_triplet(("O1", "oor", "C1r"))).has_edge("O1", "C1r")


_ID = st.text(alphabet="ABCHJOabc0123456789-:_", min_size=1, max_size=6)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(_ID, st.sampled_from(BEHAVIORS), _ID), min_size=1, max_size=30))
def test_triplet_text_round_trip_property(items):
    g = nx.DiGraph()
    used = set()
    for a, b, c in items:            # keep it a behavioral graph: deterministic, one behavior per pair
        if (a, b) in used or g.has_edge(a, c):
            continue
        used.add((a, b))
        g.add_edge(a, c, behavior=b)
    back = parse_triplet_text(to_triplet_text(g))
    assert triplets(back) == triplets(g)


# ---------------------------------------------------------------------------------------- shared maps

@needs_maps
def test_shared_map1_loads():
    g = load_graph(MAPS / "map1.json")
    assert g.number_of_nodes() > 10 and g.number_of_edges() > 10
    check_graph(g)
    assert all("kind" in a for _, a in g.nodes(data=True))
    assert {b for _, _, b in g.edges(data="behavior")} <= set(BEHAVIORS)
    assert any(k == "office" for _, k in g.nodes(data="kind"))


@needs_maps
def test_every_shared_map_loads_and_round_trips(tmp_path):
    files = sorted(MAPS.glob("*.json"))
    assert files
    for f in files:
        g = load_graph(f)
        save_graph(g, tmp_path / "m.json")
        assert graphs_equal(g, load_graph(tmp_path / "m.json")), f.name
        save_graph(g, tmp_path / "m.txt")
        assert triplets(load_graph(tmp_path / "m.txt")) == triplets(g), f.name


# ---------------------------------------------------------------------------------------- errors

def _fails(path: Path, *words: str) -> str:
    with pytest.raises(BehavenavError) as err:
        load_graph(path)
    msg = str(err.value)
    assert str(path) in msg, f"message does not name the file: {msg}"
    assert "\n" not in msg
    for w in words:
        assert w.lower() in msg.lower(), f"{w!r} not in {msg!r}"
    return msg


def test_missing_file(tmp_path):
    _fails(tmp_path / "nope.json", "does not exist")


def test_directory(tmp_path):
    _fails(tmp_path, "directory")


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root can read files without permission")
def test_unreadable_file(tmp_path):
    path = tmp_path / "locked.json"
    path.write_text(json.dumps(nx.node_link_data(_small(), edges="links")))
    path.chmod(0)
    try:
        _fails(path, "cannot read")
    finally:
        path.chmod(0o644)


def test_read_error_is_reported_with_the_file_name(tmp_path, monkeypatch):
    """The same path as an unreadable file, for when the tests run as root."""
    path = tmp_path / "locked.json"
    path.write_text("{}")

    def deny(self, *args, **kwargs):
        raise PermissionError(13, "Permission denied", str(self))
    monkeypatch.setattr(Path, "read_text", deny)
    _fails(path, "cannot read", "permission denied")


def test_not_utf8(tmp_path):
    path = tmp_path / "binary.txt"
    path.write_bytes(b"\xff\xfe\x00garbage\x80")
    _fails(path, "cannot read")


def test_invalid_json(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"nodes": [}')
    _fails(path, "invalid JSON", "line 1")


@pytest.mark.parametrize("payload,words", [
    ([1, 2, 3], ["not a node-link graph"]),
    (None, ["not a node-link graph"]),
    ({"nodes": []}, ["links"]),
    ({"nodes": 5, "links": []}, ["malformed"]),
    ({"nodes": [{"id": "A"}], "links": [{"target": "A", "behavior": "cf"}]}, ["malformed"]),
    ({"directed": True, "nodes": [{"id": "A"}, {"id": "B"}], "links": [{"source": "A", "target": "B"}]},
     ["behavior"]),
    ({"directed": True, "nodes": [{"id": "A"}, {"id": "B"}],
      "links": [{"source": "A", "target": "B", "behavior": "fly"}]}, ["fly", "accepted"]),
    ({"directed": True, "nodes": [{"id": "A"}, {"id": "B"}, {"id": "C"}],
      "links": [{"source": "A", "target": "B", "behavior": "cf"}, {"source": "A", "target": "C", "behavior": "cf"}]},
     ["deterministic"]),
    ({"directed": True, "graph": {"same_picture": [["L1"]]}, "nodes": [{"id": "A"}], "links": []},
     ["same_picture", "[name, name] pairs"]),
    ({"directed": True, "nodes": [{"id": "door-L1-left", "picture_past": {"L1": "yes"}}], "links": []},
     ["door-L1-left", "picture_past", "true", "before"]),
    ({"directed": True, "nodes": [{"id": "door-L1-left", "picture_past": [1]}], "links": []},
     ["picture_past", "[1]"]),
])
def test_bad_node_link_json(tmp_path, payload, words):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(payload))
    _fails(path, *words)


@pytest.mark.parametrize("text,words", [
    ("O1 oor C1r\nO1 fly C1r\n", [":2", "fly"]),
    ("O1 oor C1r\nthis is not a triplet at all\n", [":2", "expected"]),
    ("O1 oor\n", [":1"]),
    ("# only comments\n\n", ["no triplets"]),
    ("", ["no triplets"]),
])
def test_bad_triplet_text(tmp_path, text, words):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    _fails(path, *words)


def test_nondeterministic_triplet_text_is_refused(tmp_path):
    path = tmp_path / "nondet.txt"
    path.write_text("A cf B\nA cf C\n")
    _fails(path, "deterministic")


def test_two_behaviors_for_one_pair_are_not_silently_dropped(tmp_path):
    path = tmp_path / "dup.txt"
    path.write_text("A cf B\nA ior B\n")
    try:
        g = load_graph(path)
    except BehavenavError as exc:
        assert str(path) in str(exc)
        return
    assert len(triplets(g)) == 2


def test_json_without_directed_key_does_not_invent_reverse_edges(tmp_path):
    path = tmp_path / "nodirected.json"
    path.write_text(json.dumps({"nodes": [{"id": "A"}, {"id": "B"}],
                                "links": [{"source": "A", "target": "B", "behavior": "cf"}]}))
    assert triplets(load_graph(path)) == [("A", "cf", "B")]


def test_save_graph_to_unwritable_place(tmp_path):
    target = tmp_path / "no" / "such" / "dir" / "g.json"
    with pytest.raises(BehavenavError) as err:
        save_graph(_small(), target)
    assert str(target) in str(err.value)


def test_from_node_link_names_its_source():
    with pytest.raises(BehavenavError, match="mygraph"):
        from_node_link({"nodes": [], "links": [{"source": "A", "target": "B", "behavior": "zz"}]}, source="mygraph")


def test_offices_outside_the_largest_two_way_part_are_cut_off():
    """O3 can be left but not reached, O4 has no edges: neither is in the two-way part of O1 and O2."""
    g = from_triplets([("O1", "oor", "E1"), ("E1", "ior", "O1"), ("E1", "cf", "E2"), ("E2", "iol", "O2"),
                       ("O2", "ool", "E2b"), ("E2b", "cf", "E1b"), ("E1b", "iol", "O1"), ("O3", "oor", "E2")])
    g.add_node("O4", kind="office")
    assert cut_off_offices(g) == ["O3", "O4"]
    g.remove_edge("E1", "E2")
    assert cut_off_offices(g) == ["O2", "O3", "O4"]                  # O1 alone now (ties: the first name)
