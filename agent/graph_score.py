"""Score a learned behavioral graph against the ground truth of its building.

A learned graph (from exploration or a guided tour) names its places in its own words, so its nodes are
first **matched** to ground-truth nodes by the places they stand for (:func:`match_nodes`), then its
edges are compared as triplets (:func:`score_graph`).

How a learned node is matched, in this order (only the scorer ever reads the ground truth):

1. ``place``: a ground-truth place id the node's own evidence names (an office ``O5``, a hall mouth
   ``H1s``, a junction arrival ``J2s``), e.g. what a person said in a guided tour.
2. ``landmark``: the name under which the robot wrote the place's picture into its lmpd memory; the
   caller passes ``landmark_places`` (landmark name -> ground-truth place of that picture, recorded by
   the simulator when the memory was written, never shown to the explorer).
3. ``doors``: ``{office landmark or place: "left" | "right"}`` for a corridor decision point at office
   doors: the ground-truth entrance from which that office is entered by ``iol`` / ``ior``.
4. Nodes with no picture of their own (corridor starts): by an edge from or to a node already matched,
   ``u --b--> v`` with ``u`` matched gives ``v`` = the ground-truth ``b``-successor of ``u``'s match
   (or the ``b``-predecessor the other way round), if the kinds agree.  Such an edge is right by
   construction, so this is used only for nodes that no picture identifies.
5. A node whose id is a ground-truth node id and that has none of the above (a graph written in the
   ground truth's own names) matches that node.

Edge precision: learned edges whose matched triplet is a ground-truth edge / learned edges.  Recall:
ground-truth edges that some learned edge matches / ground-truth edges.  Both also per behavior.
"""
from __future__ import annotations

from collections import Counter

import networkx as nx

from agent.vocabulary import BEHAVIORS

_SIDE_BEHAVIOR = {"left": "iol", "right": "ior"}


def _successor(truth: nx.DiGraph, node: str, behavior: str) -> str | None:
    for _, v, b in truth.out_edges(node, data="behavior"):
        if b == behavior:
            return v
    return None


def _predecessor(truth: nx.DiGraph, node: str, behavior: str) -> str | None:
    found = [u for u, _, b in truth.in_edges(node, data="behavior") if b == behavior]
    return found[0] if len(found) == 1 else None


def _kind(graph: nx.DiGraph, node: str) -> str:
    return graph.nodes[node].get("kind", "point")


def _direct(node: str, attrs: dict, truth: nx.DiGraph, landmark_places: dict[str, str]) -> str | None:
    """Rules 1-3: the ground-truth node a learned node's own evidence names."""
    place = attrs.get("place")
    if place is None and attrs.get("landmark") is not None:
        place = landmark_places.get(str(attrs["landmark"]))
    if place is not None:
        return place if place in truth else None
    doors = attrs.get("doors")
    if isinstance(doors, dict):
        votes = Counter()
        for office, side in doors.items():
            office = landmark_places.get(str(office), office)
            if office in truth and side in _SIDE_BEHAVIOR:
                entrance = _predecessor(truth, office, _SIDE_BEHAVIOR[side])
                if entrance is not None:
                    votes[entrance] += 1
        return votes.most_common(1)[0][0] if votes else None
    return None


def match_nodes(learned: nx.DiGraph, truth: nx.DiGraph,
                landmark_places: dict[str, str] | None = None) -> dict[str, str]:
    """Learned node -> ground-truth node, for the learned nodes that can be matched (module docstring)."""
    lp = dict(landmark_places or {})
    match: dict[str, str] = {}
    for node, attrs in learned.nodes(data=True):
        m = _direct(node, attrs, truth, lp)
        if m is not None:
            match[node] = m
    changed = True
    while changed:                     # rule 4: propagate along edges to picture-less nodes
        changed = False
        for u, v, b in learned.edges(data="behavior"):
            for known, unknown, step in ((u, v, _successor), (v, u, _predecessor)):
                if known in match and unknown not in match and not _has_evidence(learned.nodes[unknown]):
                    cand = step(truth, match[known], b)
                    if cand is not None and _kind(truth, cand) == _kind(learned, unknown):
                        match[unknown] = cand
                        changed = True
    for node, attrs in learned.nodes(data=True):      # rule 5: ground-truth names
        if node not in match and not _has_evidence(attrs) and node in truth:
            match[node] = node
    return match


def _has_evidence(attrs: dict) -> bool:
    return any(attrs.get(k) is not None for k in ("place", "landmark")) or isinstance(attrs.get("doors"), dict)


def _ratio(k: int, n: int) -> float | None:
    return round(k / n, 4) if n else None


def score_graph(learned: nx.DiGraph, truth: nx.DiGraph, landmark_places: dict[str, str] | None = None,
                match: dict[str, str] | None = None) -> dict:
    """Edge precision and recall (overall and per behavior), missing and spurious places, as a JSON dict.

    ``missing_places``: ground-truth nodes no learned node matches; ``spurious_places``: learned nodes
    that match nothing; ``duplicate_places``: ground-truth nodes that several learned nodes match;
    ``wrong_edges`` / ``missing_edges``: triplets in the ground truth's names (a learned node that
    matches nothing keeps its own name, marked with ``?``).
    """
    m = match_nodes(learned, truth, landmark_places) if match is None else match
    truth_edges = {(u, b, v) for u, v, b in truth.edges(data="behavior")}

    def name(n: str) -> str:
        return m.get(n, f"?{n}")

    mapped = [(name(u), b, name(v)) for u, v, b in learned.edges(data="behavior")]
    right = [t for t in mapped if t in truth_edges]
    covered = set(right)
    per_behavior = {}
    for beh in BEHAVIORS:
        n_learned = sum(1 for t in mapped if t[1] == beh)
        n_truth = sum(1 for t in truth_edges if t[1] == beh)
        if not n_learned and not n_truth:
            continue
        per_behavior[beh] = {
            "learned": n_learned, "truth": n_truth,
            "correct": sum(1 for t in right if t[1] == beh),
            "precision": _ratio(sum(1 for t in right if t[1] == beh), n_learned),
            "recall": _ratio(sum(1 for t in covered if t[1] == beh), n_truth)}
    images = Counter(m.values())
    return {
        "precision": _ratio(len(right), len(mapped)),
        "recall": _ratio(len(covered), len(truth_edges)),
        "edges": {"learned": len(mapped), "truth": len(truth_edges), "correct": len(right)},
        "places": {"learned": learned.number_of_nodes(), "truth": truth.number_of_nodes(),
                   "matched": len(set(m.values()))},
        "per_behavior": per_behavior,
        "missing_places": sorted(set(truth.nodes) - set(m.values())),
        "spurious_places": sorted(n for n in learned.nodes if n not in m),
        "duplicate_places": sorted(g for g, k in images.items() if k > 1),
        "wrong_edges": sorted(" ".join(t) for t in set(mapped) - truth_edges),
        "missing_edges": sorted(" ".join(t) for t in truth_edges - covered),
        "match": {k: m[k] for k in sorted(m)},
    }
