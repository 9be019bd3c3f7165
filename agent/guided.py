"""Guided presentation: the behavioral graph of a building from a person's tour, given as directions.

Paper §IV-B: the map "can be inferred by a guided presentation of the environment to the robot".  A
person walks the robot round and says what it does, one behavior activation per statement; the robot
records each activation as a triplet ``<where it was | behavior | where it got to>``.

The tour format (``transcripts/tours/*.txt``), one statement per line, ``#`` starts a comment:

    you are in office 1                         the start (an office); "this is office 1" also works
    leave the office to the right               ool / oor   (any exit phrase the grammar knows)
    follow the corridor to office 2 on the left and office 3 on the right
                                                cf to the next decision point: the doors there and
                                                their side; or "... to hall 1 [from the south]",
                                                "... to junction 2 [from the west]"
    enter office 4 on the right                 iol / ior (or "enter the office on the right", then
                                                "this is office 4")
    go into office 5 across the corridor        oio
    cross the hall and take the exit on the left    chl / chr; "cross the hall" alone: chs
    at the junction turn right                  ccl / ccr; "go straight through the junction": ccc
    take the exit on the left                   a turn at the hall or junction the robot is at

Behavior statements go through :func:`grammar.parse.parse` (so "exit the room to your left" works);
``follow the corridor to ...`` and the naming statements are this module's own.  Places are named the
way a person can justify them: offices by their number (``O4``), hall mouths and junction arrivals
``H1s`` / ``J2w`` when the person says where from, doors as ``door-O2-left`` (the door of O2 with O2
on the robot's left).  Nodes a person cannot name (a corridor start after a turn, a hall reached without
"from the ...") get names of their own and are merged by the graph's determinism (:class:`GraphRecorder`).

:class:`GraphRecorder` is also what exploration (:mod:`agent.explore`) records into.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx

from agent.errors import BehavenavError
from agent.graph import Triplet

SIDES = ("left", "right")
COMPASS = {"north": "n", "east": "e", "south": "s", "west": "w"}


# ------------------------------------------------------------------------------------------ recorder
@dataclass
class GraphRecorder:
    """Builds a behavioral graph from recorded activations, merging names that stand for one place.

    Offices, hall mouths and junction arrivals are keyed by what identifies them (a place name or a
    landmark); a door decision point by the ``(office, side)`` pairs seen there (facing doors share
    one); picture-less nodes (corridor starts, unnamed arrivals) are merged when the graph's
    determinism says they are one place: one successor per (node, behavior), one ``cf`` predecessor.
    Named places that break it are conflicts (listed; the first record stays, except a cf end that
    another point's cf already leads to, which gives way to one that none does); a corridor start is
    never merged into a door point.
    """
    graph: nx.DiGraph = field(default_factory=nx.DiGraph)
    conflicts: list[str] = field(default_factory=list)
    _doors: dict[tuple[str, str], str] = field(default_factory=dict)
    _alias: dict[str, str] = field(default_factory=dict)
    _after: dict[tuple[str, str], tuple[str, str]] = field(default_factory=dict)  # a door pair split off
                                  # (``split``, ``reorder``) -> a pair of the point just before it
    unnamed_keys: frozenset = frozenset()        # door keys that name nothing yet (the explorer's start office)
    merge_doors: bool = False     # two door points followed by one decision point are one (a picture not
                                  # recognised from the other way round was written twice); exploration
                                  # leaves it off (agent.explore.MERGE_DOOR_POINTS: a misnamed end merged
                                  # two real doors)
    _count: int = 0

    # ---------------------------------------------------------------- places
    def place(self, node: str, kind: str, **attrs) -> str:
        """A place with an identity of its own (office, hall mouth, junction arrival)."""
        if node not in self.graph:
            self.graph.add_node(node, kind=kind, **attrs)
        return node

    def door(self, pairs: dict[str, str], **attrs) -> str:
        """The corridor decision point at the doors ``{office key: side}`` (side of travel)."""
        if not pairs:
            raise ValueError("a door decision point needs at least one (office, side) pair")
        at = {p: self.resolve(self._doors[p]) for p in pairs.items() if p in self._doors}
        found = list(dict.fromkeys(at.values()))
        if len(found) > 1 and len(at) == len(pairs):
            before = {p: self.resolve(self._doors[self._after[p]]) for p in at if self._after.get(p) in self._doors}
            later = {at[p] for p, n in before.items() if n in found and n != at[p]}
            first = [n for n in found if n not in later]
            if len(first) == 1:
                return first[0]                    # doors split apart stay apart: the robot is at the first
        if found:
            node = found[0]
        else:
            node = self._new_point(pairs)
            self.graph.nodes[node].update(attrs)
        for office, side in pairs.items():
            node = self.door_pair(node, office, side)
        return node

    def anonymous(self, kind: str, stem: str, **attrs) -> str:
        """A new picture-less node (a corridor start, an arrival nobody named)."""
        self._count += 1
        node = f"{stem}-{self._count}"
        self.graph.add_node(node, kind=kind, **attrs)
        return node

    def resolve(self, node: str) -> str:
        """The name a node has now (after merges)."""
        while node in self._alias:
            node = self._alias[node]
        return node

    def door_pair(self, node: str, office: str, side: str) -> str:
        """``node`` is the door point where ``office`` is on ``side``; returns its name after merging."""
        node = self.resolve(node)
        other = self._doors.get((office, side))
        if other is not None and self.resolve(other) != node:
            node = self.merge(self.resolve(other), node)
        self.graph.nodes[node].setdefault("doors", {})[office] = side
        self._doors[(office, side)] = node
        return node

    def _start_and_door(self, a: str, b: str) -> bool:
        """One of ``a``, ``b`` is a corridor start (a point without doors: where a ch or cc ends,
        before the corridor's first door) and the other a door point: never one place, whatever the
        determinism says (a wrong cf predecessor of a door merged two of a hall's exits into it on
        eval building 1000001)."""
        pa, pb = (self.graph.nodes[n] for n in (a, b))
        if pa.get("kind") != "point" or pb.get("kind") != "point":
            return False
        return bool(pa.get("doors")) != bool(pb.get("doors"))

    def _cf_from_others(self, node: str, u: str) -> bool:
        """Whether a cf from a place other than ``u`` leads to ``node``."""
        return any(b == "cf" and w != u for w, _, b in self.graph.in_edges(node, data="behavior"))

    def _named(self, node: str) -> bool:
        a = self.graph.nodes[node]
        return (any(a.get(k) is not None for k in ("place", "landmark"))
                or any(k not in self.unnamed_keys for k in (a.get("doors") or {})))

    # ---------------------------------------------------------------- edges
    def add(self, u: str, behavior: str, v: str) -> str:
        """Record the activation ``<u | behavior | v>``; returns the name ``v`` has afterwards."""
        u, v = self.resolve(u), self.resolve(v)
        for _, w, b in list(self.graph.out_edges(u, data="behavior")):
            if b == behavior and w != v:           # one successor per (place, behavior)
                if not self._named(v):
                    return self.merge(w, v)
                if not self._named(w):
                    self.merge(v, w)
                    return self.resolve(v)
                self.conflicts.append(f"{u} {behavior} leads to both {w} and {v}")
                if not (behavior == "cf" and self._cf_from_others(w, u) and not self._cf_from_others(v, u)):
                    return v
                self.graph.remove_edge(u, w)       # w follows another point already, v none: u leads to v
        if behavior == "cf":                       # one cf predecessor per decision point
            for w, _, b in list(self.graph.in_edges(v, data="behavior")):
                if b == "cf" and w != u:
                    if self._start_and_door(u, w):
                        pass                       # never one place: a conflict (one of the two is wrong)
                    elif not self._named(u):
                        self.merge(w, u)
                        return self.resolve(v)
                    elif not self._named(w) or (self.merge_doors and self.graph.nodes[u].get("doors")
                                                  and self.graph.nodes[w].get("doors")):
                        self.merge(u, w)
                        return self.resolve(v)
                    self.conflicts.append(f"{v} follows both {w} and {u} along the corridor")
        if self.graph.has_edge(u, v) and self.graph.edges[u, v]["behavior"] != behavior:
            self.conflicts.append(f"{u} -> {v} seen as {self.graph.edges[u, v]['behavior']} and {behavior}")
            return v
        self.graph.add_edge(u, v, behavior=behavior)
        return v

    def merge(self, keep: str, drop: str) -> str:
        """Make ``drop`` the same place as ``keep`` (edges and door pairs move over); returns the name
        the merged place has."""
        keep, drop = self.resolve(keep), self.resolve(drop)
        if keep == drop:
            return keep
        edges = [(a, c, dict(d)) for a, c, d in
                 list(self.graph.in_edges(drop, data=True)) + list(self.graph.out_edges(drop, data=True))]
        attrs = dict(self.graph.nodes[drop])
        doors = attrs.pop("doors", None) or {}
        for k, val in attrs.items():
            self.graph.nodes[keep].setdefault(k, val)
        self.graph.remove_node(drop)
        self._alias[drop] = keep
        for pair in doors.items():
            self._doors[pair] = keep
            self.graph.nodes[keep].setdefault("doors", {})[pair[0]] = pair[1]
        for a, c, d in edges:
            a, c = self.resolve(a), self.resolve(c)
            if a != c:
                c = self.add(a, d["behavior"], c)
                if self.graph.has_edge(a, c) and self.graph.edges[a, c]["behavior"] == d["behavior"]:
                    self.graph.edges[a, c].update(d)           # same_stop and the like move along
        return self.resolve(keep)

    def split(self, node: str, first: dict[str, str], second: dict[str, str]) -> tuple[str, str]:
        """Door point ``node`` holds two doors close together, ``first`` then ``second`` along the travel
        (one stop of the robot showed both): make them two decision points, joined by a cf marked
        ``same_stop`` (the robot stands at both at once; the executor runs it as "already there").
        cf into ``node`` goes to the first, cf out of it leaves from the second, each office's io and
        oo go with its own door.  The point keeps its name with the doors it was named by; returns
        (first point, second point)."""
        node = self.resolve(node)
        g = self.graph
        named_by = next((grp for grp in (first, second)
                         if any(node.rstrip("'") == f"door-{k}-{s}" for k, s in grp.items())), first)
        moving = second if named_by is first else first
        new = self._new_point(moving)
        a, b = (node, new) if named_by is first else (new, node)
        for k, s in moving.items():
            g.nodes[node]["doors"].pop(k, None)
            g.nodes[new]["doors"][k] = s
            self._doors[(k, s)] = new

        def home(office: str, side_of_io: str | None) -> str:
            key = g.nodes[office].get("landmark")
            if key in first or key in second:
                return a if key in first else b
            return a if side_of_io in first.values() and side_of_io not in second.values() else b

        moves = []
        for u, _, d in list(g.in_edges(node, data=True)):
            to = a if d["behavior"] == "cf" else home(u, None)
            moves.append(((u, node), (u, to), d))
        for _, v, d in list(g.out_edges(node, data=True)):
            beh = d["behavior"]
            frm = b if beh == "cf" else home(v, {"iol": "left", "ior": "right"}.get(beh))
            moves.append(((node, v), (frm, v), d))
        for old, (u, v), d in moves:
            if (u, v) != old:
                g.remove_edge(*old)
                g.add_edge(u, v, **d)
        g.add_edge(a, b, behavior="cf", same_stop=True)
        first_pair = next(iter(first.items()))
        for pair in second.items():
            self._after[pair] = first_pair
        return a, b

    def reorder(self, p: str, q: str) -> None:
        """``p`` cf ``q`` was recorded in the order their pictures passed, but ``q``'s door comes first
        (a picture hangs 0.85 m before or past its door): make it ``q`` cf ``p``, marked ``same_stop``
        (the robot stopped for ``q`` stands before both doors), with the cf into ``p`` now into ``q``
        and the cf out of ``q`` now out of ``p``."""
        p, q = self.resolve(p), self.resolve(q)
        g = self.graph
        into = [u for u, _, b in g.in_edges(p, data="behavior") if b == "cf" and u != q]
        out = [(v, d) for _, v, d in g.out_edges(q, data=True) if d["behavior"] == "cf" and v != p]
        g.remove_edge(p, q)
        for u in into:
            d = dict(g.edges[u, p])
            g.remove_edge(u, p)
            if not g.has_edge(u, q):
                g.add_edge(u, q, **d)
        for v, d in out:
            g.remove_edge(q, v)
            if not g.has_edge(p, v):
                g.add_edge(p, v, **d)
        g.add_edge(q, p, behavior="cf", same_stop=True)
        for pair in (g.nodes[p].get("doors") or {}).items():
            self._after[pair] = next(iter(g.nodes[q]["doors"].items()))

    def drop(self, node: str, into: str) -> None:
        """Remove ``node``, found to be no place (a hall's picture taken for an office door's); its
        name now means ``into``, and its door pairs name nothing."""
        node = self.resolve(node)
        for pair in (self.graph.nodes[node].get("doors") or {}).items():
            if pair in self._doors and self.resolve(self._doors[pair]) == node:
                del self._doors[pair]
        self.graph.remove_node(node)
        self._alias[node] = self.resolve(into)

    def _new_point(self, pairs: dict[str, str]) -> str:
        office, side = next(iter(pairs.items()))
        node = f"door-{office}-{side}"
        while node in self.graph or node in self._alias:     # a merged or dropped name means another place
            node += "'"
        self.graph.add_node(node, kind="point", doors={})
        return node

    def triplets(self) -> list[Triplet]:
        return sorted((u, b, v) for u, v, b in self.graph.edges(data="behavior"))


# ------------------------------------------------------------------------------------------ tours
@dataclass(frozen=True)
class Statement:
    """One tour line: ``behavior`` (or "" for a naming statement), ``target`` what the person said
    about where it leads (office name, doors, hall/junction), the line number and its text."""
    behavior: str
    lineno: int
    text: str
    name: str | None = None                       # "O4": naming, or the office entered
    doors: tuple[tuple[str, str], ...] = ()       # cf to doors: (("O2", "left"), ("O3", "right"))
    arrival: tuple[str, str, str | None] | None = None   # cf to ("hall"|"junction", "1", side or None)


_FOLLOW = re.compile(r"^(?:follow|walk along|walk down|go along|go down) the (?:corridor|hallway|hall way)"
                     r" (?:to|until|up to|as far as) (?:the doors? of )?(.+)$")
_DOOR = re.compile(r"^(?:office|room) (\d+) on (?:the |your )?(left|right)$")
_ARRIVAL = re.compile(r"^(?:the )?(hall|junction)(?: (\d+))?(?: from the (north|east|south|west))?$")
_NAMING = re.compile(r"^(?:this is|you are in|we are in|here is|start in|you start in) (?:office|room) (\d+)$")
ACCEPTED = ("'you are in office N', 'leave the office to the left|right', 'follow the corridor to office N on "
            "the left [and office M on the right]', 'follow the corridor to hall N [from the south]', "
            "'enter office N on the left|right', 'this is office N', 'go into office N across the corridor', "
            "'cross the hall [and take the exit on the left|right]', 'at the junction turn left|right', "
            "'go straight through the junction'")


def _error(lineno: int, text: str, why: str, source: str) -> BehavenavError:
    return BehavenavError(f"{source}:{lineno}: {why} in {text!r}; accepted statements: {ACCEPTED}")


def _follow(m: re.Match, lineno: int, text: str, source: str) -> Statement:
    target = m.group(1).strip()
    arrival = _ARRIVAL.match(target)
    if arrival:
        kind, number, side = arrival.groups()
        return Statement("cf", lineno, text, arrival=(kind, number or "", COMPASS.get(side) if side else None))
    doors = []
    for part in re.split(r",? and |, ", target):
        d = _DOOR.match(part.strip())
        if not d:
            raise _error(lineno, text, f"cannot read the doors {part.strip()!r}", source)
        doors.append((f"O{int(d.group(1))}", d.group(2)))
    return Statement("cf", lineno, text, doors=tuple(doors))


def _office_name(place) -> str | None:
    if place is not None and place.number is not None and place.kind in ("office", "room"):
        return f"O{int(place.number)}"
    return None


def parse_statement(text: str, lineno: int = 1, source: str = "<tour>") -> Statement:
    """One tour line (without its comment) as a :class:`Statement`."""
    from grammar.ir import Enter, Exit, Follow, Goal, Turn
    from grammar.parse import parse
    line = " ".join(text.lower().strip().rstrip(".").split())
    m = _NAMING.match(line)
    if m:
        return Statement("", lineno, text, name=f"O{int(m.group(1))}")
    m = _FOLLOW.match(line)
    if m:
        return _follow(m, lineno, text, source)
    try:
        steps = parse(line).steps
    except BehavenavError as exc:
        raise _error(lineno, text, f"cannot parse ({exc})", source) from None
    kinds = [type(s) for s in steps]
    if kinds == [Exit] and steps[0].side in SIDES:
        return Statement("oo" + steps[0].side[0], lineno, text)
    if kinds == [Enter] and steps[0].side in SIDES:
        return Statement("io" + steps[0].side[0], lineno, text, name=_office_name(steps[0].place))
    if kinds == [Enter] and steps[0].side == "across":
        return Statement("oio", lineno, text, name=_office_name(steps[0].place))
    if kinds == [Goal] and _office_name(steps[0].place):
        return Statement("", lineno, text, name=_office_name(steps[0].place))
    through = next((s.through for s in steps if isinstance(s, Follow)), None)
    turn = next((s for s in steps if isinstance(s, Turn)), None)
    if kinds in ([Follow], [Follow, Turn], [Turn]) and (turn is None or turn.side in SIDES + ("straight",)):
        where = through or (turn.at if turn is not None else None)
        side = turn.side if turn is not None else "straight"
        if where in ("hall", "junction") or (where is None and turn is not None):
            prefix = {"hall": "ch", "junction": "cc"}.get(where, "?")
            suffix = side[0] if side != "straight" else ("s" if prefix == "ch" else "c")
            return Statement(prefix + suffix, lineno, text)
    raise _error(lineno, text, "not a tour statement", source)


def parse_tour(text: str, source: str = "<tour>") -> list[Statement]:
    """Every statement of a tour text."""
    out = []
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if line:
            out.append(parse_statement(line, lineno, source))
    if not out:
        raise BehavenavError(f"{source}: the tour is empty; it starts with 'you are in office N'")
    return out


def _with_names(statements: list[Statement], source: str) -> list[Statement]:
    """Fold "this is office N" into the enter statement before it; the first line names the start."""
    out: list[Statement] = []
    for st in statements:
        if not st.behavior and out and out[-1].behavior in ("iol", "ior", "oio") and out[-1].name is None:
            prev = out.pop()
            st = Statement(prev.behavior, prev.lineno, prev.text, name=st.name)
        elif not st.behavior and out:
            raise _error(st.lineno, st.text, "a place is named right after entering it (or at the start)", source)
        elif st.behavior in ("iol", "ior", "oio") and st.name is None and st is statements[-1]:
            raise _error(st.lineno, st.text, "say which office this is ('this is office N')", source)
        out.append(st)
    for st in out:
        if st.behavior in ("iol", "ior", "oio") and st.name is None:
            raise _error(st.lineno, st.text, "say which office this is ('this is office N')", source)
    return out


def guided_graph(text: str, source: str = "<tour>") -> tuple[nx.DiGraph, list[str]]:
    """The behavioral graph a tour presents (node names as in the module docstring) and the conflicts
    found while recording it (statements that contradict earlier ones; empty for a consistent tour)."""
    statements = _with_names(parse_tour(text, source), source)
    first = statements[0]
    if first.behavior or first.name is None:
        raise _error(first.lineno, first.text, "a tour starts by naming the office the robot is in", source)
    rec = GraphRecorder()
    here = rec.place(first.name, "office", place=first.name)
    starts = {"oo": "office", "oi": "office", "io": "point", "cf": "point", "ch": "hall", "cc": "junction"}
    words = {"office": "an office", "point": "a corridor", "hall": "a hall", "junction": "a junction"}
    for st in statements[1:]:
        here = rec.resolve(here)
        kind = rec.graph.nodes[here]["kind"]
        b = st.behavior
        if b.startswith("?"):                     # "take the exit on the left": at a hall or a junction
            if kind not in ("hall", "junction"):
                raise _error(st.lineno, st.text, f"the robot is at {here} ({kind}), not at a hall or junction", source)
            b = ("ch" if kind == "hall" else "cc") + b[2:]
        if starts[b[:2]] != kind:
            raise _error(st.lineno, st.text, f"{b} starts in {words[starts[b[:2]]]}, but the robot is at {here}, "
                         f"not in {words[starts[b[:2]]]} but in {words.get(kind, kind)}", source)
        if b in ("ool", "oor"):
            target = rec.door({here: "left" if b == "ool" else "right"})
        elif b in ("iol", "ior", "oio"):
            target = rec.place(st.name, "office", place=st.name)
            if b != "oio":
                here = rec.door_pair(here, st.name, "left" if b == "iol" else "right")
        elif b == "cf" and st.arrival:
            akind, number, side = st.arrival
            name = f"{'H' if akind == 'hall' else 'J'}{number}{side}" if number and side else None
            target = rec.place(name, akind, place=name) if name else rec.anonymous(akind, akind + number)
        elif b == "cf":
            target = rec.door(dict(st.doors))
        else:                                     # ch*, cc*: into a corridor start nobody can name
            target = rec.anonymous("point", "start")
        here = rec.add(here, b, target)
    return rec.graph, list(rec.conflicts)


def load_tour(path: str | Path) -> tuple[nx.DiGraph, list[str]]:
    """:func:`guided_graph` of a tour file."""
    from agent.files import read_text_file
    return guided_graph(read_text_file(path, "tour file", "a tour text file"), source=str(path))


# ------------------------------------------------------------------------------------------ writing tours
def _say(truth: nx.DiGraph, u: str, b: str, v: str) -> str:
    """The statement a person who knows the building says for the ground-truth edge ``u b v``."""
    side = {"l": "left", "r": "right"}
    if b in ("ool", "oor"):
        return f"leave the office to the {side[b[2]]}"
    if b in ("iol", "ior"):
        return f"enter office {v[1:]} on the {side[b[2]]}"
    if b == "oio":
        return f"go into office {v[1:]} across the corridor"
    if b == "cf":
        a = truth.nodes[v]
        if a["kind"] in ("hall", "junction"):
            where = a.get("hall") or a.get("junction")
            return f"follow the corridor to {a['kind']} {where[1:]} from the {_COMPASS_NAME[a['side']]}"
        doors = []
        for _, o, ob in sorted(truth.out_edges(v, data="behavior")):
            if ob in ("iol", "ior"):
                doors.append(f"office {o[1:]} on the {side[ob[2]]}")
        return "follow the corridor to " + " and ".join(doors)
    if b.startswith("ch"):
        return "cross the hall" + ("" if b == "chs" else f" and take the exit on the {side[b[2]]}")
    return "go straight through the junction" if b == "ccc" else f"at the junction turn {side[b[2]]}"


_COMPASS_NAME = {v: k for k, v in COMPASS.items()}


def tour_of(truth: nx.DiGraph, start: str) -> str:
    """A tour that shows every edge of ``truth`` at least once, from office ``start``: the walk a
    person who knows the building would take (nearest unshown edge next).  For tests and samples."""
    if truth.nodes.get(start, {}).get("kind") != "office":
        raise BehavenavError(f"a tour starts in an office; {start!r} is not one of the graph's offices")
    lines = [f"you are in office {start[1:]}"]
    todo = set(truth.edges)
    here = start
    while todo:
        lengths, paths = nx.single_source_dijkstra(truth, here)
        nearest = min((e for e in todo if e[0] in lengths), key=lambda e: (lengths[e[0]], e), default=None)
        if nearest is None:
            break
        walk = paths[nearest[0]] + [nearest[1]]
        for a, c in zip(walk, walk[1:]):
            lines.append(_say(truth, a, truth.edges[a, c]["behavior"], c))
            todo.discard((a, c))
        here = nearest[1]
    if truth.nodes[here].get("kind") == "point" and not truth.nodes[here].get("doors"):
        nxt = next((v for _, v, b in truth.out_edges(here, data="behavior") if b == "cf"), None)
        if nxt is not None:   # do not end on a corridor start: nothing there names it
            lines.append(_say(truth, here, "cf", nxt))
    return "\n".join(lines) + "\n"
