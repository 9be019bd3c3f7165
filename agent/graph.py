"""Behavioral graphs: load, save and check them.

A behavioral graph is a ``networkx.DiGraph`` whose nodes are places (offices, halls, junction
arrivals, corridor points) with a ``kind`` attribute and optional ``name``, and whose edges carry a
``behavior`` from :data:`agent.vocabulary.BEHAVIORS` (a cf edge learned by exploring may also carry
``same_stop``: two doors that one stop of the robot serves, see :func:`agent.executor.same_stop`; and
any edge ``inferred``: added from the corridor's order of doors, never run, see :mod:`agent.corridor_order`).
Two interchange forms:

* networkx node-link JSON, ``nx.node_link_data(G, edges="links")`` (the maps in
  ``shared/data/zang/maps`` load as they are), and
* triplet text, one ``place behavior place`` per line, ``#`` starts a comment.

These are plain functions over ``DiGraph`` in the spirit of networkx: no wrapper class.
"""
from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Iterable

import networkx as nx

from agent.errors import BehavenavError
from agent.vocabulary import BEHAVIORS

Triplet = tuple[str, str, str]

_KIND_BY_PREFIX = (
    (re.compile(r"^O-?\d+$"), "office"),
    (re.compile(r"^R-?\d+$"), "room"),
    (re.compile(r"^K-?\d+$"), "kitchen"),
    (re.compile(r"^B-?\d+$"), "bathroom"),
    (re.compile(r"^H\d+[nesw]?$"), "hall"),
    (re.compile(r"^J\d+[nesw]?$"), "junction"),
)


def kind_from_id(node: str) -> str:
    """Guess a node's kind from its id (used for triplet text, which carries no attributes)."""
    for pattern, kind in _KIND_BY_PREFIX:
        if pattern.match(node):
            return kind
    return "point"


def format_triplet(triplet: Triplet) -> str:
    """The paper's notation: ``<O1 | oor | C1r>``."""
    a, b, c = triplet
    return f"<{a} | {b} | {c}>"


def triplets(graph: nx.DiGraph) -> list[Triplet]:
    """All edges as ``(place, behavior, place)``, in a stable order."""
    return sorted((u, d["behavior"], v) for u, v, d in graph.edges(data=True))


def from_triplets(items: Iterable[Triplet], *, source: str = "<triplets>") -> nx.DiGraph:
    """Build a graph from triplets; node kinds are guessed from ids."""
    graph = nx.DiGraph()
    for i, (a, b, c) in enumerate(items, 1):
        if b not in BEHAVIORS:
            raise BehavenavError(
                f"{source}: triplet {i} ({a} {b} {c}): unknown behavior {b!r}; "
                f"accepted: {' '.join(BEHAVIORS)}")
        for node in (a, c):
            if node not in graph:
                graph.add_node(node, kind=kind_from_id(node))
        if graph.has_edge(a, c) and graph.edges[a, c]["behavior"] != b:
            raise BehavenavError(
                f"{source}: triplet {i} ({a} {b} {c}): {a} -> {c} already has behavior "
                f"{graph.edges[a, c]['behavior']}; a pair of places takes one behavior")
        graph.add_edge(a, c, behavior=b)
    check_graph(graph, source=source)
    return graph


def parse_triplet_text(text: str, *, source: str = "<text>") -> nx.DiGraph:
    """Parse the triplet text form (``O1 oor C1r`` per line, ``#`` comments, blank lines ignored)."""
    items: list[Triplet] = []
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.strip("<>").replace("|", " ").split()
        if len(parts) != 3:
            raise BehavenavError(
                f"{source}:{lineno}: expected 'place behavior place', got {raw.strip()!r}")
        if parts[1] not in BEHAVIORS:
            raise BehavenavError(
                f"{source}:{lineno}: unknown behavior {parts[1]!r}; accepted: {' '.join(BEHAVIORS)}")
        items.append((parts[0], parts[1], parts[2]))
    if not items:
        raise BehavenavError(f"{source}: no triplets found")
    return from_triplets(items, source=source)


def to_triplet_text(graph: nx.DiGraph) -> str:
    """Serialise as triplet text (loses node attributes other than what ids imply, and edge attributes
    other than the behavior)."""
    header = "# behavioral graph: place behavior place\n"
    return header + "".join(f"{a} {b} {c}\n" for a, b, c in triplets(graph))


def to_node_link(graph: nx.DiGraph) -> dict:
    """The node-link dict of a graph (``edges="links"``, as the shared maps use)."""
    return nx.node_link_data(graph, edges="links")


def from_node_link(data: dict, *, source: str = "<json>") -> nx.DiGraph:
    """Load a node-link dict, checking that it is a behavioral graph."""
    if not isinstance(data, dict) or "nodes" not in data:
        raise BehavenavError(f"{source}: not a node-link graph (expected an object with 'nodes' and 'links')")
    key = "links" if "links" in data else "edges" if "edges" in data else None
    if key is None:
        raise BehavenavError(f"{source}: node-link graph has no 'links' list")
    # node-link without these keys would load undirected, inventing a reverse edge for every behavior
    data = {**data, "directed": data.get("directed", True), "multigraph": data.get("multigraph", False)}
    try:
        graph = nx.node_link_graph(data, edges=key)
    except (KeyError, TypeError, nx.NetworkXError) as exc:
        raise BehavenavError(f"{source}: malformed node-link graph: {exc}") from None
    if not isinstance(graph, nx.DiGraph) or graph.is_multigraph():
        graph = nx.DiGraph(graph)
    check_graph(graph, source=source)
    same = graph.graph.get("same_picture")
    if same is not None and not (isinstance(same, list) and all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(n, str) for n in p) for p in same)):
        raise BehavenavError(f"{source}: graph attribute 'same_picture' must be a list of [name, name] pairs "
                             f"of picture names, got {json.dumps(same)[:80]}")
    for node, attrs in graph.nodes(data=True):
        attrs.setdefault("kind", kind_from_id(str(node)))
        past = attrs.get("picture_past")
        if past is not None and not (isinstance(past, dict) and all(
                isinstance(k, str) and isinstance(v, bool) for k, v in past.items())):
            raise BehavenavError(f"{source}: node {node!r}: 'picture_past' must map picture names to true "
                                 f"(hangs past its door) or false (before it), got {json.dumps(past)[:80]}")
    return graph


def check_graph(graph: nx.DiGraph, *, source: str = "<graph>") -> None:
    """Raise BehavenavError unless every edge has a known behavior and behaviors are deterministic."""
    seen: dict[tuple[str, str], str] = {}
    for u, v, d in graph.edges(data=True):
        b = d.get("behavior")
        if b not in BEHAVIORS:
            raise BehavenavError(
                f"{source}: edge {u} -> {v} has behavior {b!r}; accepted: {' '.join(BEHAVIORS)}")
        if (u, b) in seen and seen[(u, b)] != v:
            raise BehavenavError(
                f"{source}: behavior {b} from {u} leads to both {seen[(u, b)]} and {v}; "
                "a behavioral graph must be deterministic")
        seen[(u, b)] = v


def load_graph(path: str | Path) -> nx.DiGraph:
    """Load a graph file: node-link JSON (``.json``) or triplet text (anything else)."""
    from agent.files import read_text_file
    path = Path(path)
    text = read_text_file(path, "graph file", "a .json or triplet text file")
    stripped = text.lstrip()
    if path.suffix.lower() == ".json" or stripped.startswith("{"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise BehavenavError(f"graph file {path}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
        return from_node_link(data, source=str(path))
    return parse_triplet_text(text, source=str(path))


def save_graph(graph: nx.DiGraph, path: str | Path) -> None:
    """Write node-link JSON (``.json``) or triplet text (any other suffix)."""
    path = Path(path)
    try:
        if path.suffix.lower() == ".json":
            path.write_text(json.dumps(to_node_link(graph), indent=1, default=_json_default) + "\n", encoding="utf-8")
        else:
            path.write_text(to_triplet_text(graph), encoding="utf-8")
    except OSError as exc:
        raise BehavenavError(f"cannot write graph file {path}: {exc.strerror or exc}") from None


def _json_default(value):
    try:
        return value.item()  # numpy scalars
    except AttributeError:
        raise TypeError(f"cannot serialise {type(value).__name__}") from None


def graphs_equal(a: nx.DiGraph, b: nx.DiGraph) -> bool:
    """Same nodes with the same attributes and the same behavior edges."""
    return dict(a.nodes(data=True)) == dict(b.nodes(data=True)) and triplets(a) == triplets(b)


def cut_off_offices(graph: nx.DiGraph) -> list[str]:
    """Offices outside the largest set of offices that plans join both ways (the strongly connected
    part of the graph holding the most offices): a mission between one of them and an office of that
    set cannot be planned, whatever the executor does.  A learned graph tells this about itself,
    without the ground truth."""
    offices = {n for n, k in graph.nodes(data="kind") if k == "office"}
    parts = sorted((part & offices for part in nx.strongly_connected_components(graph)), key=sorted)
    best = max(parts, key=len, default=set())        # ties: the part with the first names
    return sorted(offices - best)


def place_nodes(graph: nx.DiGraph) -> list[str]:
    """Nodes that are named destinations (offices, rooms, halls, ...), not anonymous points."""
    return [n for n, k in graph.nodes(data="kind") if k not in ("point", "junction")]
