"""Pictures written twice: one landmark that exploration wrote into the memory under two names.

A picture that lmpd does not recognise as it passes is written anew (``agent.explore``), and where
that happens to a known picture the graph gets a copy of its places: a second office, second door
points, and cf edges between a door point and its own copy (the ground truth has no such loop).  The
views a picture is *written* from are taken facing it, so two writings of one picture agree far more
than those of two pictures do: on the memories that exploration wrote on the 20 eval buildings
(session 29's code), the mean cosine between their keys was 0.8 or more for 56 of the 70 pairs of
names written for one place and for 1 of the 1586 pairs of different places.  The names are compared
by their agreeing slots (:func:`agreeing_slots`): on session 33's and session 29's 20 eval
explorations that moved 3 and 4 pairs of one picture over 0.8, and no pair of two.

:func:`twice_written` finds such pairs in a finished exploration and :func:`merge_pictures` makes each
one place again: offices and hall mouths of the two names become one node, door points that serve
the two names on one side become one, and the memory keeps one name with the slots of both.  It runs
on the finished graph, so the robot's path never depends on it.  A picture that shares a door point
with another picture (facing doors, doors close together) is left alone: a name misread there has
already joined two real doors, and merging it would join their corridors too (eval 1000016: O1's
second name hung on O2's door point).
"""
from __future__ import annotations

import networkx as nx
import numpy as np

from agent.perception import LandmarkMemory

#: mean key cosine from which two written names are one picture (see the module docstring)
MIN_COS = 0.8
#: ... for two names on one side of the two door points of a ``same_stop`` cf (see :func:`same_stop_pairs`)
SAME_STOP_COS = 0.5


def picture_kinds(graph: nx.DiGraph) -> dict[str, str]:
    """Picture name -> the kind of place it marks in ``graph`` ("office" or "hall")."""
    kinds = {}
    for _, a in graph.nodes(data=True):
        if a.get("landmark") is not None and a.get("kind") in ("office", "hall"):
            kinds.setdefault(a["landmark"], a["kind"])
        for picture in a.get("doors") or {}:
            kinds.setdefault(picture, "office")
    return kinds


def agreeing_slots(keys: np.ndarray) -> np.ndarray:
    """The slots of one name that agree with its others.  A slot whose mean cosine with the rest is
    below 0 was written from a view whose region was not the picture, and it drags down the mean
    with every other name (eval 1000017: L11's fourth slot, -0.46 against its other three, which
    agreed 0.56-0.96 among themselves; its three names of O7 scored 0.36-0.53 against each other,
    0.84-0.88 without such slots).  With fewer than 3 slots, or fewer than 2 left, all of them."""
    keys = np.asarray(keys, np.float32)
    if len(keys) < 3:
        return keys
    own = ((keys @ keys.T).sum(1) - 1.0) / (len(keys) - 1)
    keep = own >= 0.0
    return keys[keep] if keep.sum() >= 2 else keys


def keys_agreement(memory: LandmarkMemory, a: str, b: str) -> float:
    """The mean cosine between the agreeing slots of names ``a`` and ``b``: MIN_COS or more, one picture."""
    return float((agreeing_slots(memory.keys_of(a)) @ agreeing_slots(memory.keys_of(b)).T).mean())


def shared_pictures(graph: nx.DiGraph) -> set[str]:
    """Pictures named at a door point together with another picture (facing or close doors)."""
    return {p for _, a in graph.nodes(data=True) if len(a.get("doors") or {}) > 1 for p in a["doors"]}


def same_stop_pairs(graph: nx.DiGraph) -> set[frozenset[str]]:
    """Pairs of names on one side of the two door points of a ``same_stop`` cf.  One stop serves
    doors close together on opposite walls; two doors on one wall are 2 m or more apart (an office is
    3 m wide, its door 1-2 m into it), so such a pair is one door whose picture was written twice.
    On session 35's 20 eval explorations all 5 such pairs were (keys' cosine 0.75-0.95), and none of
    the 90 pairs on one side of a plain cf was (at most 0.71)."""
    out = set()
    for u, v, d in graph.edges(data=True):
        if d.get("behavior") == "cf" and d.get("same_stop"):
            for a, side_a in (graph.nodes[u].get("doors") or {}).items():
                for b, side_b in (graph.nodes[v].get("doors") or {}).items():
                    if a != b and side_a == side_b:
                        out.add(frozenset((a, b)))
    return out


def same_pictures(graph: nx.DiGraph, memory: LandmarkMemory, min_cos: float = MIN_COS,
                  same_stop_cos: float = SAME_STOP_COS) -> list[tuple[str, str, float]]:
    """``(a, b, cosine)`` for the pairs of names that are one picture by their keys but that
    :func:`twice_written` leaves alone, one of them sharing a door point with another picture, or
    both on one side of a ``same_stop`` cf (:func:`same_stop_pairs`, where keys need only agree
    ``same_stop_cos``): both places stay, and a plan to one accepts a sighting of the other and may
    end at the other (``same_picture`` in the graph's attributes, read by :func:`agent.executor.marks`
    and :func:`agent.planner.same_place`).  ``a`` is the name written first."""
    kinds, shared, stop = picture_kinds(graph), shared_pictures(graph), same_stop_pairs(graph)
    names = [p for p in memory.places if p in kinds]
    out = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            one_stop = frozenset((a, b)) in stop
            if kinds[a] == kinds[b] and (a in shared or b in shared or one_stop):
                cos = keys_agreement(memory, a, b)
                if cos >= (same_stop_cos if one_stop else min_cos):
                    out.append((a, b, cos))
    return out


def twice_written(graph: nx.DiGraph, memory: LandmarkMemory, min_cos: float = MIN_COS) -> list[tuple[str, str, float]]:
    """``(kept, dropped, cosine)`` for each picture written again under another name, best pairs
    first; the name written first is kept, and chains (three names of one picture) merge into it."""
    kinds = picture_kinds(graph)
    shared = shared_pictures(graph)
    names = [p for p in memory.places if p in kinds and p not in shared]
    pairs = sorted(((keys_agreement(memory, a, b), a, b)
                    for i, a in enumerate(names) for b in names[i + 1:] if kinds[a] == kinds[b]), reverse=True)
    root: dict[str, str] = {}

    def find(p: str) -> str:
        while root.get(p, p) != p:
            p = root[p]
        return p

    out = []
    for cos, a, b in pairs:
        if cos < min_cos:
            break
        ra, rb = find(a), find(b)
        if ra != rb:
            keep, drop = sorted((ra, rb), key=memory.places.index)
            root[drop] = keep
            out.append((keep, drop, cos))
    return out


def merge_pictures(graph: nx.DiGraph, memory: LandmarkMemory, pairs: list[tuple[str, str, float]]) -> nx.DiGraph:
    """The graph with each pair's two names made one place (a new graph); ``memory`` is merged in place.

    Edges are the union of both copies' (a node may so get two successors for one behavior where the
    copies disagreed: both were recorded, and which is right is not known here); an edge between a
    place and its own copy is dropped."""
    rename: dict[str, str] = {}
    for keep, drop, _ in pairs:
        rename[drop] = keep
    name = {p: _root(rename, p) for p in rename}
    node_of: dict[str, str] = {}
    by_landmark = {(a.get("landmark"), a.get("kind")): n for n, a in graph.nodes(data=True)
                   if a.get("landmark") is not None and a.get("landmark") not in name}
    holder: dict[tuple[str, str], str] = {}
    for n, a in graph.nodes(data=True):
        if a.get("landmark") in name:
            node_of[n] = by_landmark.get((name[a["landmark"]], a.get("kind")), n)
        for picture, side in (a.get("doors") or {}).items():
            if picture not in name:
                holder.setdefault((picture, side), n)
    for n, a in graph.nodes(data=True):
        for picture, side in (a.get("doors") or {}).items():
            if picture in name:
                node_of[n] = holder.setdefault((name[picture], side), node_of.get(n, n))
    out = nx.DiGraph()
    for n, a in graph.nodes(data=True):
        m = node_of.get(n, n)
        if m not in out:
            out.add_node(m, **{k: (dict(v) if isinstance(v, dict) else v) for k, v in graph.nodes[m].items()})
            if out.nodes[m].get("landmark") in name:
                out.nodes[m]["landmark"] = name[out.nodes[m]["landmark"]]
        if a.get("doors"):
            doors = out.nodes[m].setdefault("doors", {})
            for picture, side in a["doors"].items():
                doors[name.get(picture, picture)] = side
            for picture in [p for p in doors if p in name]:
                del doors[picture]
        if a.get("picture_past"):             # where each picture hangs (agent.explore.PICTURE_PAST)
            past = out.nodes[m].setdefault("picture_past", {})
            for picture, value in a["picture_past"].items():
                past.setdefault(name.get(picture, picture), value)
            for picture in [p for p in past if p in name]:
                del past[picture]
    kept_first = sorted(graph.edges(data=True), key=lambda e: (e[0] in node_of) + (e[1] in node_of))
    for u, v, d in kept_first:
        mu, mv = node_of.get(u, u), node_of.get(v, v)
        if mu != mv and not out.has_edge(mu, mv):
            out.add_edge(mu, mv, **d)
    for keep, drop, _ in pairs:
        memory.merge(name.get(keep, keep), drop)
    return out


def _root(rename: dict[str, str], p: str) -> str:
    while p in rename:
        p = rename[p]
    return p
