"""Which graph nodes a person means by "office 3", "Office-3", "the kitchen", "hall 1".

Matching uses what a person can read on a map: a node's ``name`` or ``label`` ("Office-3",
"kitchen"), its ``kind``, and, for typed ids, the id itself (``O-3``/``O3``).  The result is a penalty
per node: 0 for a clear match, a little more for a loose one (right number, wrong kind), so grounding
can still prefer the walk that fits the rest of the direction.
"""
from __future__ import annotations

import re
from typing import Optional

import networkx as nx

from grammar.ir import PlaceRef

#: kinds that are places one can enter (not corridor points, junction arrivals or hall mouths)
_NOT_PLACES = ("point", "junction", "hall", "corridor")
_ALIASES = {"bathroom": ("bathroom", "restroom", "toilet", "washroom"),
            "meeting room": ("meeting room", "conference room", "meeting"),
            "printer room": ("printer room", "copy room", "print room")}
#: kind-only words that mean "any place" ("enter the room on the left")
_GENERIC = ("room",)
KIND_MISMATCH = 0.3  # "the office" when the place is a room
NUMBER_ONLY = 0.5  # "room 5" when the map has Office-5 but no Room-5


def _norm(text: str) -> str:
    return re.sub(r"[\s_\-]+", "", str(text).lower())


class PlaceIndex:
    """Names, kinds and numbers of a graph's places, built once per graph."""

    def __init__(self, graph: nx.DiGraph):
        self.graph = graph
        self.places: list[str] = []
        self.halls: list[str] = []
        self._names: dict[str, tuple[str, ...]] = {}
        self._numbers: dict[str, Optional[str]] = {}
        self._cache: dict[PlaceRef, dict[str, float]] = {}
        for node, attrs in graph.nodes(data=True):
            kind = str(attrs.get("kind", "point"))
            names = [str(attrs[k]) for k in ("name", "label") if attrs.get(k)]
            if kind == "hall" or attrs.get("hall"):
                self.halls.append(node)
            if kind in _NOT_PLACES:
                continue
            self.places.append(node)
            self._names[node] = tuple(_norm(n) for n in names) + (_norm(node),)
            m = re.search(r"(\d+)\D*$", str(attrs.get("name") or node))
            self._numbers[node] = str(int(m.group(1))) if m else None

    def is_place(self, node: str) -> bool:
        return node in self._names

    def display(self, node: str) -> str:
        return str(self.graph.nodes[node].get("name") or node)

    def matches(self, ref: PlaceRef) -> dict[str, float]:
        """Nodes that ``ref`` may mean, with a penalty each (empty: nothing on this map fits).

        Cached per reference: the same few names come up again and again.  Do not mutate."""
        if ref not in self._cache:
            self._cache[ref] = self._matches(ref)
        return self._cache[ref]

    def _matches(self, ref: PlaceRef) -> dict[str, float]:
        if ref.kind == "hall":
            return self._hall_matches(ref)
        out: dict[str, float] = {}
        if ref.ident:
            want = _norm(ref.ident)
            for node in self.places:
                if want in self._names[node] or _norm(node) == want:
                    out[node] = 0.0
            if out:
                return out
        if ref.number is not None:
            full = _norm(f"{ref.kind}-{ref.number}")
            letter = (ref.kind or "?")[0]
            for node in self.places:
                names = self._names[node]
                if full in names or _norm(node) in (f"{letter}{ref.number}", f"{letter}-{ref.number}"):
                    out[node] = 0.0
                elif self._numbers[node] == ref.number and self._kind_is(node, ref.kind):
                    out[node] = 0.0
            if not out:
                for node in self.places:
                    if self._numbers[node] == ref.number:
                        out[node] = NUMBER_ONLY
            return out
        for node in self.places:
            if ref.kind in _GENERIC or ref.kind is None:
                out[node] = 0.0
            elif self._kind_is(node, ref.kind):
                out[node] = 0.0
            elif ref.kind == "office":
                out[node] = KIND_MISMATCH
        return out

    def _kind_is(self, node: str, kind: Optional[str]) -> bool:
        attrs = self.graph.nodes[node]
        words = _ALIASES.get(kind or "", (kind or "",))
        have = [str(attrs.get("kind", "")).lower(), str(attrs.get("label", "")).lower()]
        return any(w and any(h.startswith(w) for h in have) for w in words)

    def _hall_matches(self, ref: PlaceRef) -> dict[str, float]:
        out: dict[str, float] = {}
        for node in self.halls:
            attrs = self.graph.nodes[node]
            names = {_norm(x) for x in (attrs.get("name"), attrs.get("hall"), node) if x}
            if ref.number is None or _norm(f"hall-{ref.number}") in names or _norm(f"h{ref.number}") in names:
                out[node] = 0.0
        return out

    def known(self, limit: int = 8) -> str:
        names = sorted({self.display(n) for n in self.places})
        more = f", ... ({len(names)} in all)" if len(names) > limit else ""
        return ", ".join(names[:limit]) + more
