"""Grounding: route IR + behavioral graph + start place -> a walk on the graph (a triplet plan).

Each IR step can be done in a few ways from a given node (a *segment*: a short run of edges) -
"turn left" is ``cf* ccl`` at the next junction, or ``ool`` when still in a room; "the second door
on the left" is ``cf*`` to the second node with an ``iol`` edge, then ``iol``.  A segment that fits the
words only loosely (a miscounted door, an unmentioned intersection passed straight) costs a small
penalty; a step that cannot be done at all may be skipped, and an edge no step explains may be
walked, each at the cost of one whole phrase.  A Dijkstra search over (node, step) then finds the walk
with the least penalty, then the fewest edges - "satisfy the most phrases, then the shortest" - and
walks that tie on penalty but end elsewhere make the direction *ambiguous*.

Everything is structural: a junction is a node with ``cc*`` edges, a hall crossing one with ``ch*``
edges, a door an ``iol``/``ior``/``oio`` edge.  Ids are never parsed (except by
:mod:`grammar.places`, to match names a person typed).
"""
from __future__ import annotations

import heapq
import itertools
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Optional, Union

import networkx as nx

from agent.errors import BehavenavError
from grammar.ir import LAST, Enter, Exit, Follow, Goal, Route, Step, Turn
from grammar.places import PlaceIndex

Edge = tuple[str, str, str]

# Penalties, in hundredths of a phrase (integers keep ties exact).
SKIP = 100  # a phrase that could not be followed at all
FREE = 100  # an edge that no phrase asked for
LOOSE_EXIT = 50  # leaving a room though the words never said so (and which way)
PASS = 40  # going straight through a junction/hall the words did not mention
PASS_NAMED = 25  # ... when the destination is named, so passing is less of a guess
BEND = 25  # following the corridor round a corner with only one way on, unmentioned
ORDINAL_OFF = 30  # "the second door" that is really the first or third
ORDINAL_STEP = 15  # ... and each door further off
SIDE_OFF = 50  # a named place on the other side than said
DOOR_AS_TURN = 50  # "take the next right" meaning a door, not a corridor
LATER_DOOR = 10  # each door passed when the words say just "the door on the left"
WHERE_OFF = 30  # "at the end" / "at the hall" where the turn is not quite that
IMMEDIATE_OFF = 30  # "immediately" but only after walking on
WRONG_EXIT = 80  # "exit to the left" when that room's door only leads right
INTO_ONLY = 20  # "through the hall" read as "into the hall" (the next phrase says which way)
END_IN_CORRIDOR = 60  # the words stop in a corridor: the walk may stop there too
EXIT_ACROSS = 30  # "exit the room" with nothing else: the door across is the only place to be
LEAVE_AGAIN = 40  # a turn read as leaving the place just entered
ARRIVED_TURN = 60  # ... or as a remark about it ("on your right, just past the sink")
ANY_SIDE = 10  # an ordinal that fits only when doors on both sides are counted
BESIDE_PLAIN = 30  # "the door to the right of the bed" read as just a door on the right
#: A door placed by a landmark ("the door on the left after the sofa") cannot be counted: the graph
#: does not know where the sofa is.  People name a landmark when a door is too far along to count,
#: and on train (tune and check alike) the farthest door of the stretch before the next junction is
#: the one meant about twice as often as the nearest: each door nearer than that costs this much.
LANDMARK_NEARER = 10

_BENDS = ("ccl", "ccr", "chl", "chr")
_SIDE_DOOR = {"left": ("iol",), "right": ("ior",), None: ("iol", "ior")}
_SIDE_TURN = {"left": ("ccl", "chl"), "right": ("ccr", "chr"), "straight": ("ccc", "chs"),
              None: ("ccl", "ccr", "chl", "chr")}
NO_BACK = "*"  # after walking past doors: no door at the current node counts any more
STOP = "stop"  # the walk ends here, in a corridor
#: After a turn, ``back`` holds the turn's behavior, so a phrase that restates it ("cross Hall-0 to the
#: left. Enter the corridor on the left") can be recognised as already done.
TURNS = ("ccc", "ccl", "ccr", "chs", "chl", "chr")
HALL_TURNS = ("chs", "chl", "chr")


@dataclass(frozen=True)
class Segment:
    edges: tuple[Edge, ...]
    end: str
    back: Optional[str]  # doors at `end` leading to this node are not counted (None: all count)
    penalty: int
    note: str = ""


@dataclass
class Grounding:
    """The result of grounding one route: the best walk and how it was found."""

    edges: list[Edge]
    goal: Optional[str]
    penalty: int
    skipped: list[tuple[int, str]]  # (step index, node where it could not be followed)
    unasked: list[Edge]  # edges walked that no phrase asked for
    ambiguous: bool
    alternatives: list[str]
    trace: list[dict] = field(default_factory=list)


class GraphIndex:
    """What grounding needs from a graph, computed once: out-edges by behavior, places, chains."""

    def __init__(self, graph: nx.DiGraph):
        self.graph = graph
        self.out: dict[str, dict[str, str]] = {n: {} for n in graph.nodes}
        for u, v, b in graph.edges(data="behavior"):
            self.out[u][b] = v
        self.places = PlaceIndex(graph)
        self._chains: dict[tuple[str, int], list[tuple[str, tuple[Edge, ...], int]]] = {}
        self._bfs: dict[str, dict[str, tuple[Edge, ...]]] = {}
        self.rows: dict[tuple, list] = {}  # doors along a chain, counted (see _numbered)

    def is_place(self, node: str) -> bool:
        return self.places.is_place(node)

    def chain(self, node: str, max_pass: int = 2) -> list[tuple[str, tuple[Edge, ...], int, int]]:
        """Positions straight ahead of ``node``: (node, edges to get there, legs, cost).

        Follows ``cf``; at a junction or hall goes on straight (``ccc``/``chs``), and round a bend
        (a corner with one way on), at most ``max_pass`` times (``legs`` counts them).  ``cost`` is
        the penalty for passing them unmentioned.  This is the line along which people count doors
        and along which "go down the hall" goes."""
        key = (node, max_pass)
        if key not in self._chains:
            out = [(node, (), 0, 0)]
            seen = {node}
            cur, edges, legs, cost = node, (), 0, 0
            while True:
                o = self.out[cur]
                if "cf" in o:
                    b = "cf"
                elif legs >= max_pass:
                    break
                elif "ccc" in o or "chs" in o:
                    b = "ccc" if "ccc" in o else "chs"
                    legs, cost = legs + 1, cost + PASS
                elif len(bends := [x for x in o if x in _BENDS]) == 1:  # a corner, doors there or not
                    b = bends[0]
                    legs, cost = legs + 1, cost + BEND
                else:
                    break
                nxt = o[b]
                if nxt in seen:
                    break
                edges = edges + ((cur, b, nxt),)
                cur = nxt
                seen.add(cur)
                out.append((cur, edges, legs, cost))
            self._chains[key] = out
        return self._chains[key]

    def paths_from(self, node: str) -> dict[str, tuple[Edge, ...]]:
        """Shortest walks (fewest edges) from ``node`` to every node it reaches."""
        if node not in self._bfs:
            paths: dict[str, tuple[Edge, ...]] = {node: ()}
            queue = deque([node])
            while queue:
                u = queue.popleft()
                for b, v in sorted(self.out[u].items()):
                    if v not in paths:
                        paths[v] = paths[u] + ((u, b, v),)
                        queue.append(v)
            self._bfs[node] = paths
        return self._bfs[node]


def index(graph: Union[nx.DiGraph, GraphIndex]) -> GraphIndex:
    return graph if isinstance(graph, GraphIndex) else GraphIndex(graph)


# ------------------------------------------------------------------ segments per step

#: How ordinals count doors.  "same": the n-th door on that side (the spec: iol branches passed);
#: "any": the n-th point with a door on either side, where the n-th has one on that side.  "any"
#: is kinder to graphs that miss doors nobody walked through (the reconstructed Zang maps).
COUNT_MODE = "same"


def _numbered(gi: GraphIndex, chain, side: Optional[str], back: Optional[str], start: str,
              mode: Optional[str] = None) -> list[tuple[int, str, str, "Count"]]:
    """Doors along a chain on ``side`` (None: either): (position, behavior, place, count).

    ``count`` holds the ordinal a person would give the door counting from the chain start, on that
    side only (the spec) and counting every position with a door on either side (kinder to graphs
    that miss doors nobody walked through), each with the ordinal of the last such door before the
    chain passes its next junction (for "the last door").  Doors at the first position do not
    count when we just came out of one of them.  Cached per graph: the same rows come up again and
    again while one direction is grounded."""
    skip_first = back is not None and back not in TURNS
    mode = mode or COUNT_MODE
    key = (id(chain), side, skip_first, start, mode)
    cached = gi.rows.get(key)
    if cached is None:
        cached = gi.rows[key] = _count_rows(gi, chain, side, skip_first, start, mode)
    return cached


def _count_rows(gi: GraphIndex, chain, side: Optional[str], skip_first: bool, start: str,
                mode: str) -> list[tuple[int, str, str, "Count"]]:
    wanted = _SIDE_DOOR[side]
    out = []
    seen_positions = 0
    seen_wanted = 0
    for i, (x, _, passes, _) in enumerate(chain):
        o = gi.out[x]
        if i == 0 and skip_first:
            continue
        doors = [(b, o[b]) for b in ("iol", "ior") if b in o and o[b] != start]
        if not doors:
            continue
        seen_positions += 1
        for b, t in doors:
            if b not in wanted:
                continue
            seen_wanted += 1
            same = seen_positions if side is None else seen_wanted
            out.append((i, b, t, same, seen_positions, passes))
    last_same: dict[int, int] = {}
    last_any: dict[int, int] = {}
    for _, _, _, same, anyn, passes in out:
        last_same[passes] = max(last_same.get(passes, 0), same)
        last_any[passes] = max(last_any.get(passes, 0), anyn)
    return [(i, b, t, Count(anyn if mode == "any" else same, anyn, last_same[passes], last_any[passes]))
            for i, b, t, same, anyn, passes in out]


@dataclass(frozen=True)
class Count:
    """Where a door stands in a row of doors: its ordinal on its side and among all door positions,
    and the ordinals of the last door of the row both ways."""

    same: int
    any: int
    last_same: int
    last_any: int


def _ordinal_penalty(ordinal: Optional[int], count: Count) -> int:
    """0 for the door the words count to; more the further off ("the fourth" of three: the third).

    Counted on the door's side first; counting doors on both sides is a fallback (people sometimes
    count every door, and the graphs may lack doors on the side named) at ANY_SIDE more."""
    if ordinal is None:
        return 0
    if ordinal == LAST:
        return min(_off(count.last_same - count.same), _off(count.last_any - count.any) + ANY_SIDE)
    return min(_off(count.same - ordinal), _off(count.any - ordinal) + ANY_SIDE)


def _off(off: int) -> int:
    off = abs(off)
    return 0 if off == 0 else ORDINAL_OFF + ORDINAL_STEP * (off - 1)


def _exit(step: Exit, gi: GraphIndex, node: str, back, start: str) -> list[Segment]:
    o = gi.out[node]
    if not gi.is_place(node) or not any(b in o for b in ("ool", "oor", "oio")):
        return [Segment((), node, back, 0, "already out")]
    want = {"left": ("ool",), "right": ("oor",), "across": ("oio",), "straight": ("oio",)}.get(step.side or "", ())
    segs = []
    for b in ("ool", "oor", "oio"):
        if b not in o:
            continue
        if step.side is None:
            if b != "oio":
                segs.append(Segment(((node, b, o[b]),), o[b], node, 0))
        elif b in want:
            segs.append(Segment(((node, b, o[b]),), o[b], node, 0))
        elif b != "oio" and not any(w in o for w in want):
            segs.append(Segment(((node, b, o[b]),), o[b], node, WRONG_EXIT, f"no door to the {step.side}"))
    if step.side is None:
        segs.append(Segment((), node, back, 0, "exit left to the next phrase"))
        if "oio" in o:
            segs.append(Segment(((node, "oio", o["oio"]),), o["oio"], None, EXIT_ACROSS, "straight across"))
    return segs


def _turn(step: Turn, gi: GraphIndex, node: str, back, start: str) -> list[Segment]:
    o = gi.out[node]
    segs: list[Segment] = []
    if gi.is_place(node):
        if node != start and _SIDE_DOOR.get(step.side) == (back,) and not step.again:
            # "go to the first door on your left. Turn left into it": already did
            segs.append(Segment((), node, back, 10, "already turned in"))
            return segs
        b = {"left": "ool", "right": "oor", "straight": "oio"}.get(step.side)
        if b in o and step.ordinal in (None, 1):
            pen = WHERE_OFF if step.at or step.ordinal else 0
            if node != start:  # leaving a place the walk went into: more often a remark on it
                pen += LEAVE_AGAIN
            segs.append(Segment(((node, b, o[b]),), o[b], node, pen, "out of the room"))
        if node != start:
            segs.append(Segment((), node, back, ARRIVED_TURN, "a remark about where you are"))
        return segs
    if back in TURNS and not step.ordinal and not step.again and (
            back[2] == step.side[0] if step.side is not None else back[2] in "lr"):
        segs.append(Segment((), node, back, 10, "just did"))  # "cross the hall to the left. Take the left corridor"
    chain = gi.chain(node)
    turns = _SIDE_TURN.get(step.side, ())
    offers = [i for i, (x, _, _, _) in enumerate(chain) if any(b in gi.out[x] for b in turns)]
    for n, i in enumerate(offers, 1):
        x, edges, passes, cost = chain[i]
        for b in turns:
            if b not in gi.out[x]:
                continue
            pen = _ordinal_penalty(step.ordinal, Count(n, n, len(offers), len(offers)))
            if step.ordinal is None:
                pen += cost
            hall = b.startswith("ch")
            if step.at == "end" and ("cf" in gi.out[x] or hall):
                pen += WHERE_OFF if "cf" in gi.out[x] else WHERE_OFF * 2
            elif step.at == "junction" and hall:
                pen += WHERE_OFF // 3
            elif step.at == "hall" and not hall:
                pen += WHERE_OFF
            if step.immediate and any(e[1] == "cf" for e in edges):
                pen += IMMEDIATE_OFF
            segs.append(Segment(edges + ((x, b, gi.out[x][b]),), gi.out[x][b], b, pen))
    if step.side in ("left", "right") and step.at != "hall":
        line = gi.chain(node)
        for i, b, t, count in _numbered(gi, line, step.side, back, start):
            x, edges, passes, cost = line[i]
            n = count.same
            pen = DOOR_AS_TURN + _ordinal_penalty(step.ordinal, count) + cost
            if step.at in ("junction", "end"):  # "turn right at the intersection" is not a door
                pen += WHERE_OFF
            if step.ordinal is None:
                pen += LATER_DOOR * (n - 1)
            if step.immediate and i > 0:
                pen += IMMEDIATE_OFF
            segs.append(Segment(edges + ((x, b, t),), t, b, pen, "a door, not a corridor"))
    return segs


def _follow(step: Follow, gi: GraphIndex, node: str, back) -> list[Segment]:
    segs: list[Segment] = []
    if step.doors is not None:
        line = gi.chain(node, 0)
        doors = []
        for i, (x, _, _, _) in enumerate(line):
            targets = [gi.out[x][b] for b in ("iol", "ior") if b in gi.out[x]]
            if i == 0:
                targets = [t for t in targets if back != NO_BACK and t != back]
            if targets:
                doors.append(i)
        if len(doors) >= step.doors > 0:
            x, edges, _, _ = line[doors[step.doors - 1]]
            segs.append(Segment(edges, x, NO_BACK, 0))
        segs.append(Segment((), node, back, 30, "counting the doors from here"))
        return segs
    if step.through is not None:
        if back in HALL_TURNS and step.through == "hall":
            return [Segment((), node, back, 10, "already crossing")]
        want = ("chs", "ccc") if step.through == "hall" else ("ccc", "chs")
        chain = gi.chain(node, 3)
        for x, edges, passes, pen in chain:
            for b in want:
                if b in gi.out[x]:
                    segs.append(Segment(edges + ((x, b, gi.out[x][b]),), gi.out[x][b], b,
                                        pen + (0 if b == want[0] else WHERE_OFF)))
                    break
            if any(b.startswith("ch" if step.through == "hall" else "cc") for b in gi.out[x]):
                # "go through hall 0 and take a left": into it; the next phrase turns
                segs.append(Segment(edges, x, None if edges else back, pen + INTO_ONLY, "into it"))
        return segs
    if step.until is not None:
        if back in HALL_TURNS and step.until == "hall":
            return [Segment((), node, back, 10, "already in the hall")]
        chain = gi.chain(node, 2 if step.until == "hall" else 0)
        for x, edges, passes, pen in chain:
            o = gi.out[x]
            if "cf" in o and step.until != "hall":
                continue
            if step.until == "junction" and not any(b.startswith("cc") for b in o):
                pen += WHERE_OFF
            if step.until == "hall" and not any(b.startswith("ch") for b in o):
                if passes or "cf" in o:
                    continue
                pen += WHERE_OFF
            segs.append(Segment(edges, x, None if edges else back, pen))
        return segs
    return [Segment((), node, back, 0)]


def _beside(step: Enter, gi: GraphIndex, node: str, back, start: str) -> list[Segment]:
    """'The door to the right of the bed', the bed on the wall ahead: round the first corner to the
    right (or left), and the door is right there on the other hand; or, where no corner comes, the
    door is just one on that side, further along (a landmark placed it) - at BESIDE_PLAIN more."""
    match = gi.places.matches(step.place) if step.place is not None else None
    door = "iol" if step.side == "right" else "ior"
    segs: list[Segment] = []
    t = gi.out[node].get(door)
    if back in TURNS and back[2] == step.side[0] and t is not None and (match is None or t in match):
        # "turn to the right and enter the office just on the right side of the bed": turned already
        segs.append(Segment(((node, door, t),), t, door, _place_pen(gi, match, t), "just turned"))
    for x, edges, _, cost in gi.chain(node):
        turns = [b for b in _SIDE_TURN[step.side] if b in gi.out[x]]
        for b in turns:
            y = gi.out[x][b]
            t = gi.out[y].get(door)
            if t is not None and t != start and (match is None or t in match):
                segs.append(Segment(edges + ((x, b, y), (y, door, t)), t, door, cost + _place_pen(gi, match, t)))
        if turns:
            break
    plain = replace(step, beside=False, landmark=True)
    return segs + [replace(s, penalty=s.penalty + BESIDE_PLAIN) for s in _enter(plain, gi, node, back, start)]


def _enter(step: Enter, gi: GraphIndex, node: str, back, start: str) -> list[Segment]:
    if step.beside and step.side in ("left", "right") and not gi.is_place(node):
        return _beside(step, gi, node, back, start)
    places = gi.places
    match = places.matches(step.place) if step.place is not None else None
    segs: list[Segment] = []
    if gi.is_place(node):
        same_door = step.side is None or _SIDE_DOOR.get(step.side) == (back,)
        if node != start and same_door and (match is None or node in match):
            # "Room-1 will be on the right ... It's the last room on the right": the same door again
            segs.append(Segment((), node, back, _place_pen(gi, match, node) if match else 10, "already there"))
        t = gi.out[node].get("oio")
        if t is not None and (match is None or t in match) and step.side in ("across", "straight", None):
            pen = _place_pen(gi, match, t) + (0 if step.side else 20)
            segs.append(Segment(((node, "oio", t),), t, None, pen, "the door across"))
        return segs
    if step.side in ("across", "straight"):  # the door facing the one just left
        for b in ("iol", "ior"):
            t = gi.out[node].get(b)
            if t is not None and t != back and back not in (None, NO_BACK) and (match is None or t in match):
                segs.append(Segment(((node, b, t),), t, None, _place_pen(gi, match, t), "the door across"))
    side = step.side if step.side in ("left", "right") else None
    chain = gi.chain(node)
    pass_pen = PASS_NAMED if match else PASS
    for want, off in ((side, 0), ("left" if side == "right" else "right", SIDE_OFF)):
        if off and (side is None or match is None):
            break
        doors = _numbered(gi, chain, want, back, start)
        stretch = _stretch(chain, doors)
        for i, b, t, count in doors:
            n = count.same
            if match is not None and t not in match:
                continue
            x, edges, passes, cost = chain[i]
            pen = off + cost * pass_pen // PASS + _place_pen(gi, match, t)
            if step.ordinal is not None:
                pen += _ordinal_penalty(step.ordinal, count)
            elif step.landmark or match is None:
                pen += _uncounted(n, stretch, step.landmark)
            segs.append(Segment(edges + ((x, b, t),), t, b, pen))
    return segs


def _stretch(chain, doors) -> int:
    """How many of ``doors`` (from :func:`_numbered`) lie before the chain's first junction."""
    return sum(1 for i, *_ in doors if chain[i][2] == 0)


def _uncounted(n: int, stretch: int, landmark: bool) -> int:
    """The cost of taking the ``n``-th door when the words give no count: the nearest fits "the door
    on the left" best; a door placed by a landmark is more likely the last before the junction
    (``stretch`` doors in all)."""
    return LANDMARK_NEARER * abs(stretch - n) if landmark else LATER_DOOR * (n - 1)


def _place_pen(gi: GraphIndex, match: Optional[dict[str, float]], t: str) -> int:
    """How well place ``t`` fits what the words call it, in hundredths of a phrase (place matches
    are in whole phrases: "the office" that is a room costs 0.3 of one)."""
    return round(100 * match[t]) if match is not None else 0


def _goal(step: Goal, gi: GraphIndex, node: str, back, start: str) -> list[Segment]:
    match = gi.places.matches(step.place)
    segs = []
    paths = gi.paths_from(node)
    for t, pen in match.items():
        if t == start:
            continue
        if t == node:
            segs.append(Segment((), node, None, pen, "already there"))
        elif t in paths and t != node:
            segs.append(Segment(paths[t], t, None, pen, "shortest way"))
    return segs


def segments(step: Step, gi: GraphIndex, node: str, back, start: str) -> list[Segment]:
    """The ways ``step`` can be done from ``node`` (``back``: the place just left, if any)."""
    if isinstance(step, Exit):
        return _exit(step, gi, node, back, start)
    if isinstance(step, Goal):
        return _goal(step, gi, node, back, start)
    if isinstance(step, Turn):
        segs = _turn(step, gi, node, back, start)
    elif isinstance(step, Follow):
        if gi.is_place(node) and step.until == "hall" and step.hall is None and node == start:
            segs = [Segment((), node, back, 10, "out into the hallway")]  # "walk into the hall and turn right"
        elif gi.is_place(node):
            # "walk directly across the hall (into office 2)": the door facing this one
            t = gi.out[node].get("oio")
            segs = [Segment(((node, "oio", t),), t, None, 0, "across")] if t and step.through == "hall" else []
            if node != start:  # already arrived: "you will see a vase in the far corner" describes the room
                segs.append(Segment((), node, back, 20, "describes the room"))
        else:
            segs = _follow(step, gi, node, back)
    else:
        segs = _enter(step, gi, node, back, start)
    if node == start and gi.is_place(node) and not (isinstance(step, Turn) and segs):
        # The words skipped leaving the room ("go down the hall and ..."): leave either way.
        for b in ("ool", "oor"):
            t = gi.out[node].get(b)
            if t is not None:
                for s in segments(step, gi, t, node, start):
                    segs.append(Segment(((node, b, t),) + s.edges, s.end, s.back,
                                        s.penalty + LOOSE_EXIT, "left the room first"))
    return segs


# ------------------------------------------------------------------ search

def ground(route: Route, graph: Union[nx.DiGraph, GraphIndex], start: str) -> Grounding:
    """The walk from ``start`` that follows the most phrases of ``route``, then the shortest."""
    gi = index(graph)
    if start not in gi.out:
        raise BehavenavError(f"start {start!r} is not a node of the graph")
    # Skipping a phrase or walking an unasked edge costs a whole phrase, so when some walk does
    # without both, a search without them finds the same best walk (and its ties) - much faster.
    found = _search(route.steps, gi, start, relax=False)
    if found is None or found[1][0] >= SKIP:
        found = _search(route.steps, gi, start, relax=True)
    if found is None:
        return Grounding([], None, SKIP * max(len(route.steps), 1), [(0, start)], [], False, [],
                         [{"error": f"no walk from {start} reaches a place"}])
    parent, (pen, _length, state), ties = found
    edges, trace, skipped = _unwind(parent, state, route.steps)
    unasked = [tuple(t["unasked"]) for t in trace if "unasked" in t]
    return Grounding(edges, state[0], pen, skipped, unasked, bool(ties), ties, trace)


def _search(steps: tuple[Step, ...], gi: GraphIndex, start: str, relax: bool):
    """Dijkstra over (node, next step, back) by (penalty, edges).  ``relax``: also allow skipping a
    phrase and walking edges no phrase asked for.  Returns (parents, best final, tied goals)."""
    n = len(steps)
    ends_in_corridor = n > 0 and not isinstance(steps[-1], (Enter, Goal))
    tick = itertools.count()
    first = (start, 0, None)  # (node, index of the next step, back)
    best: dict[tuple, tuple[int, int]] = {first: (0, 0)}
    parent: dict[tuple, tuple] = {first: (None, (), "")}
    heap = [(0, 0, 0, first)]
    finals: dict[str, tuple[int, int, tuple]] = {}
    limit: Optional[int] = None
    seg_cache: dict[tuple, list[Segment]] = {}
    push = heapq.heappush
    while heap:
        pen, length, _, state = heapq.heappop(heap)
        if best.get(state) != (pen, length):
            continue
        if limit is not None and pen > limit:
            break
        node, k, back = state
        if k == n and node != start and (back == STOP or gi.is_place(node)):
            if node not in finals:
                finals[node] = (pen, length, state)
                if limit is None:
                    limit = pen
            continue
        moves: list[tuple[tuple, int, tuple[Edge, ...], str]] = []
        if k < n:
            key = (k, node, back)
            if key not in seg_cache:
                seg_cache[key] = segments(steps[k], gi, node, back, start)
            for s in seg_cache[key]:
                moves.append(((s.end, k + 1, s.back), s.penalty, s.edges,
                              s.note or ("followed" if not s.penalty else "loosely")))
            if relax:
                moves.append(((node, k + 1, back), SKIP, (), "skipped"))
        elif not gi.is_place(node) and node != start and ends_in_corridor:
            moves.append(((node, k, STOP), END_IN_CORRIDOR, (), "stop here"))
        if relax:
            for b, v in gi.out[node].items():
                if v != start:
                    nb = node if b in ("ool", "oor") else b if b in TURNS else None
                    moves.append(((v, k, nb), FREE, ((node, b, v),), "unasked"))
        for nxt, p, edges, how in moves:
            cost = (pen + p, length + len(edges))
            old = best.get(nxt)
            if old is None or cost < old:
                best[nxt] = cost
                parent[nxt] = (state, edges, how)
                push(heap, (cost[0], cost[1], next(tick), nxt))
    if not finals:
        return None
    ranked = sorted(finals.values(), key=lambda f: f[:2])
    top = ranked[0]
    ties = [f[2][0] for f in ranked[1:] if f[0] == top[0]]
    return parent, top, ties


def _unwind(parent, state, steps) -> tuple[list[Edge], list[dict], list[tuple[int, str]]]:
    chunks = []
    while True:
        prev, edges, how = parent[state]
        if prev is None:
            break
        chunks.append((prev, state, edges, how))
        state = prev
    chunks.reverse()
    edges: list[Edge] = []
    trace: list[dict] = []
    skipped: list[tuple[int, str]] = []
    for prev, cur, seg, how in chunks:
        edges.extend(seg)
        if not seg and prev[1] == cur[1]:  # stopping in the corridor
            trace.append({"stop": cur[0]})
            continue
        if prev[1] == cur[1]:  # an edge no phrase asked for
            trace.append({"unasked": list(seg[0])})
            continue
        k = prev[1]
        if how == "skipped":
            skipped.append((k, prev[0]))
        trace.append({"phrase": steps[k].text, "from": prev[0], "to": cur[0], "how": how,
                      "plan": [list(e) for e in seg]})
    return edges, trace, skipped
