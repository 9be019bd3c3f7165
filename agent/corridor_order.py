"""One order of doors per corridor: what exploration learned one way completes what it learned the other way.

Along a corridor the decision points come in one order, and travelling the other way meets them in
reverse (:mod:`agent.ground_truth` builds both directions from one list).  Exploration records each
direction by its own cf runs, and a cf can miss a door whose picture never passed in view (the first
cf after an ``oo`` starts past pictures close ahead at the side: ``agent.explore.BACK_AFTER_OO_M``).
Each door point names its offices and sides (``doors``); the same offices on the other sides name
the point that serves them the other way (its *mirror*).  So a cf ``u -> v`` that the other way
passes a door between (``v' -> w' -> u'``) skipped ``w``, and a cf that one way has and the other
lacks can be read off.  These functions repair the finished graph; the robot's path never depends
on them.  Every edge they add is marked ``inferred``; the callers list what changed.
"""
from __future__ import annotations

from collections import defaultdict

import networkx as nx

from agent.vocabulary import SUBGOAL_OF

OTHER_SIDE = {"left": "right", "right": "left"}


def _door_points(graph: nx.DiGraph) -> list[str]:
    return [n for n, a in graph.nodes(data=True) if a.get("kind") == "point" and a.get("doors")]


def _cf_out(graph: nx.DiGraph, node: str) -> list[str]:
    return [v for _, v, b in graph.out_edges(node, data="behavior") if b == "cf"]


def _has_cf_in(graph: nx.DiGraph, node: str) -> bool:
    return any(b == "cf" for _, _, b in graph.in_edges(node, data="behavior"))


def _points_by_door(graph: nx.DiGraph) -> dict[tuple[str, str], str]:
    """(office, side) -> the door point that holds that door."""
    return {(office, side): n for n in _door_points(graph) for office, side in graph.nodes[n]["doors"].items()}


def mirrors(graph: nx.DiGraph) -> dict[str, str]:
    """Door point -> the one point that holds all its doors on the other sides, where that holds
    both ways (points whose offices are spread over several points the other way have none)."""
    at = _points_by_door(graph)
    out = {}
    for n in _door_points(graph):
        found = {at.get((office, OTHER_SIDE[side])) for office, side in graph.nodes[n]["doors"].items()}
        if len(found) == 1 and None not in found:
            out[n] = found.pop()
    return {n: m for n, m in out.items() if m != n and out.get(m) == n}


def _orient(graph: nx.DiGraph, mirror: dict[str, str]) -> dict[str, int]:
    """+1 / -1 for the two directions of each corridor (a component of cf edges and mirror pairs);
    0 for the points of a component where cf and mirrors disagree about which way is which."""
    label: dict[str, int] = {}
    for seed in sorted(mirror):
        if seed in label:
            continue
        label[seed], stack, members, bad = 1, [seed], [seed], False
        while stack:
            u = stack.pop()
            near = [(mirror[u], -label[u])] + [(v, label[u]) for v in _cf_out(graph, u) if v in mirror]
            near += [(w, label[u]) for w, _, b in graph.in_edges(u, data="behavior") if b == "cf" and w in mirror]
            for v, sign in near:
                if v not in label:
                    label[v] = sign
                    members.append(v)
                    stack.append(v)
                elif label[v] != sign:
                    bad = True
        if bad:
            label.update({n: 0 for n in members})
    return label


def repair_skips(graph: nx.DiGraph) -> list[tuple[str, str, list[str]]]:
    """Re-route each cf between door points that skipped doors the other direction has between them:
    ``u -> v`` becomes ``u -> w1 -> ... -> v`` (the skipped doors' points this way, which must exist).
    Corridors whose two directions order their doors in contradiction (a cycle) are left as they are.
    Changes ``graph`` in place; returns (u, v, new chain) for each cf re-routed."""
    mirror = mirrors(graph)
    label = _orient(graph, mirror)
    plus = lambda n: n if label[n] == 1 else mirror[n]      # the pair's point in the +1 direction
    order = nx.DiGraph()                                    # pairs (by their +1 point) in corridor order
    for u in mirror:
        if label[u]:
            order.add_node(plus(u))
            for v in _cf_out(graph, u):
                if v in mirror and label[v] == label[u]:
                    order.add_edge(*((plus(u), plus(v)) if label[u] == 1 else (plus(v), plus(u))))
    cyclic = {n for c in nx.strongly_connected_components(order) if len(c) > 1 for n in c}
    changes = []
    for u in sorted(mirror):
        for v in _cf_out(graph, u):
            if not label[u] or v not in mirror or label[v] != label[u] or plus(u) in cyclic or plus(v) in cyclic:
                continue
            a, b = (plus(u), plus(v)) if label[u] == 1 else (plus(v), plus(u))
            between = nx.descendants(order, a) & nx.ancestors(order, b)
            if not between:
                continue
            chain = list(nx.topological_sort(order.subgraph(between | {a, b})))
            if any(not order.has_edge(x, y) for x, y in zip(chain, chain[1:])):
                continue                                    # the doors between are not in one known order
            changes.append((u, v, chain if label[u] == 1 else [mirror[x] for x in reversed(chain)]))
    need: dict[str, set[str]] = defaultdict(set)
    for _, _, chain in changes:
        for x, y in zip(chain, chain[1:]):
            need[x].add(y)
    done = [(u, v, chain) for u, v, chain in changes if all(len(need[x]) == 1 for x in chain[:-1])]
    for u, v, chain in done:
        if graph.has_edge(u, v):
            graph.remove_edge(u, v)
        for x, y in zip(chain, chain[1:]):
            for w in _cf_out(graph, x):
                if w != y:
                    graph.remove_edge(x, w)
            if not graph.has_edge(x, y):
                graph.add_edge(x, y, behavior="cf", inferred=True)
    return done


def fill_reverse(graph: nx.DiGraph) -> list[tuple[str, str]]:
    """Add ``v' -> u'`` for each cf ``u -> v`` between door points with mirrors where ``v'`` has no
    cf out and ``u'`` no cf in (the other way was never followed there).  In place; returns the added."""
    mirror, added = mirrors(graph), []
    for u, v, b in list(graph.edges(data="behavior")):
        if b != "cf" or u not in mirror or v not in mirror:
            continue
        x, y = mirror[v], mirror[u]
        if x != y and not graph.has_edge(x, y) and not _cf_out(graph, x) and not _has_cf_in(graph, y):
            graph.add_edge(x, y, behavior="cf", inferred=True)
            added.append((x, y))
    return added


def _other_way(graph: nx.DiGraph, node: str, at: dict[tuple[str, str], str], last: bool) -> str | None:
    """The point that serves ``node``'s doors the other way: the one point holding them on the other
    sides, or of two such points joined by one cf, the ``last`` (else the first) of the two."""
    found = {at.get((office, OTHER_SIDE[side])) for office, side in graph.nodes[node]["doors"].items()} - {None}
    if len(found) == 1:
        return found.pop()
    if len(found) == 2:
        a, b = sorted(found)
        for first, second in ((a, b), (b, a)):
            if second in _cf_out(graph, first) and first not in _cf_out(graph, second):
                return second if last else first
    return None


def reach_islands(graph: nx.DiGraph, start: str) -> list[tuple[str, str]]:
    """Add ``v' -> u'`` for each cf ``u -> v`` between door points where ``u'`` (the point of ``u``'s
    doors the other way) has no cf in and the graph cannot reach it from ``start``, even if ``v'``
    has a cf out already (which :func:`fill_reverse` requires it not to): an office whose door points
    only relocalising got to is otherwise no place a plan can go to.  Eval 1000007: O7's two door
    points had io, oo and one cf out, and the cf that ends at one of them had gone on to a wrong
    point; the missions to O7 could not be planned.  In place; returns the added."""
    if start not in graph:
        return []
    at, added = _points_by_door(graph), []
    for u, v, b in list(graph.edges(data="behavior")):
        if b != "cf" or not graph.nodes[u].get("doors") or not graph.nodes[v].get("doors"):
            continue
        x, y = _other_way(graph, v, at, last=True), _other_way(graph, u, at, last=False)
        if x is None or y is None or x == y or graph.has_edge(x, y) or _has_cf_in(graph, y) \
                or y in nx.descendants(graph, start):
            continue
        graph.add_edge(x, y, behavior="cf", inferred=True)
        added.append((x, y))
    return added


def infer_untried_io(graph: nx.DiGraph, untried: list[tuple[str, str]]) -> list[tuple[str, str, str]]:
    """Add ``p -io-> office`` for each untried (door point, io) whose side holds exactly one office
    that the graph knows (its picture passed there on that side; the robot never got to try it).
    In place; returns the added triplets."""
    return _infer_io(graph, [(p, b) for p, b in untried if b in ("iol", "ior")])


def infer_known_io(graph: nx.DiGraph) -> list[tuple[str, str, str]]:
    """Add ``p -io-> office`` at every door point whose side holds exactly one office that the graph
    knows and has no io that way, tried or not: the picture passed there, so its door is there.  An
    io that failed from that point (or was never run: the plans to get there failed) does not make
    the door go away, and a mission that gets there by cf tries it again.  In place; returns the
    added triplets."""
    return _infer_io(graph, [(p, b) for p in _door_points(graph) for b in ("iol", "ior")])


def infer_offices(graph: nx.DiGraph, skip: set[str] = frozenset()) -> list[tuple[str, str, str]]:
    """Add the office behind a door whose picture passed both ways (on one side of one door point, on
    the other side of another) but that no office node carries: the robot never got in (its io failed,
    or entered the facing door), yet the door is there.  Each point gets the io into it and the office
    the oo back out to it (an office on a point's left is entered by ``iol`` and left by ``ool`` onto
    that point's direction, on its right by ``ior`` / ``oor``).  Pictures in ``skip`` (names whose
    office is known under another name) are left alone.  In place; returns the added triplets."""
    known = {a.get("landmark") for _, a in graph.nodes(data=True)}      # offices' and halls' pictures
    sides: dict[str, dict[str, str]] = defaultdict(dict)
    for n in _door_points(graph):
        for picture, side in graph.nodes[n]["doors"].items():
            sides[picture].setdefault(side, n)
    added = []
    for picture, at in sorted(sides.items()):
        office = f"office-{picture}"
        if picture in known or picture in skip or set(at) != {"left", "right"} or office in graph:
            continue
        graph.add_node(office, kind="office", landmark=picture)
        for side, point in sorted(at.items()):
            io, oo = ("iol", "ool") if side == "left" else ("ior", "oor")
            graph.add_edge(point, office, behavior=io, inferred=True)
            graph.add_edge(office, point, behavior=oo, inferred=True)
            added += [(point, io, office), (office, oo, point)]
    return added


def _infer_io(graph: nx.DiGraph, wanted: list[tuple[str, str]]) -> list[tuple[str, str, str]]:
    added = []
    for point, behavior in wanted:
        if point not in graph:
            continue
        side = SUBGOAL_OF[behavior]
        keys = [k for k, s in (graph.nodes[point].get("doors") or {}).items() if s == side]
        office = f"office-{keys[0]}" if len(keys) == 1 else None
        if office in graph and not graph.has_edge(point, office) \
                and not any(b == behavior for _, _, b in graph.out_edges(point, data="behavior")):
            graph.add_edge(point, office, behavior=behavior, inferred=True)
            added.append((point, behavior, office))
    return added
