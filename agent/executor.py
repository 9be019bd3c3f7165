"""The vision-only executor: runs a triplet plan one behavior activation at a time on a :class:`Body`.

It sees what the robot sees and knows what it commanded, nothing more: a :class:`agent.observation.Body`
gives camera frames and collision flags, never a pose (this module imports nothing from ``sim``; a test
checks it).  The behavioral graph is its map, the landmark memory its knowledge of the pictures, and
``picture_sides`` what the guided tour said about each office picture (hung before or past its door).

Behaviors do not know when to stop; perception does (paper §III-C), smoothed over a few frames because
``pd`` and ``lmpd`` are per-frame classifiers:

* ``oo`` (ool/oor): ``pd`` says corridor steadily (after at least OO_MIN_M of travel), then the turn
  has settled (small commanded omega) after OO_AFTER_M more metres of own odometry (commanded
  velocities integrated: proprioception, not the pose).  When the next door along is the goal's and
  at most SHORT_HOP_M away on the map, oo hands over to io as soon as the robot is in the corridor
  (it would otherwise settle past that door) and the one-triplet cf is skipped.  An oo that pd
  still puts in the office after OO_TURN_STEPS (the net dithering, mostly facing away from the door)
  turns round on the spot once;
* ``cf`` (a run of consecutive cf triplets is ONE activation): ends at the run's last place.  An
  entrance is marked by the pictures of the offices behind its doors, which hang on the corridor wall
  beside each door; once ``lmpd`` recognises one of them in 2 of 4 frames and its best-matching image
  region reaches the side of the image, the robot is about 1.7 m before the picture: it goes on 0.05 m
  if the picture hangs past its door, 1.8 m if before it (io episodes start 0.5-2 m before the door).
  A junction arrival is marked by its own picture: on the right-hand wall before the junction when the
  corridor goes on (same rule, 2.5 m on), else on the wall ahead (CF_AHEAD_M after it is first seen
  steadily).  A hall mouth ends on ``pd`` "hall".  A target "lost" in mid-image is a recognition
  drop-out, not the picture leaving the view (nor is one that stood still in the image, far down the
  corridor, see ``_drifted_out``), and one replaced by another place's picture at the same image
  column was that picture, misrecognised (a design confusion).  With ``map_prior`` (off by default:
  switching then comes from perception alone) the map's length of the run (graph node x/y, see
  :func:`corridor_metres`) and own odometry are a prior, not the switch: a picture trigger that would
  stop more than CF_EARLY_M before the expected place is ignored (a neighbour's view of the picture, a
  false recognition); a door nearer than the camera can show its picture (CF_SHORT_M) and a run that
  recognised nothing by CF_OVERSHOOT_M past the expected place end by odometry.  Where the run starts is known
  only roughly: past its first place by what the behavior before it typically leaves (CF_START_AHEAD_M;
  unknown after a re-plan, then there is no prior).  A target door right beside the office just left
  (the first place on) shows its picture only while the oo turns out of the door: if the target's
  picture was recognised steadily then and last seen at the image side of its door, the cf stops after
  CF_CARRY_M (without this, perception alone would follow the corridor to its end).  A cf between two
  doors that one stop serves (``same_stop``, learned by exploring: close doors whose pictures pass in
  the other order or together) ends where it starts, and a run to the second may stop at the first's
  pictures;
* ``io``/``oio``: ``pd`` office steadily once the commanded turn towards the door is done (oio: after
  having been in the corridor), plus a little more travel so that the whole body is through the door,
  or the net stopping there (a shallow office; not after a steady "hall");
* ``ch``/``cc``: the commanded turn is done (integrated omega within a tolerance of the intended
  turn) and the robot is out in the exit corridor (``pd`` corridor, enough travel).

Trouble: an oo can leave its office the wrong way (1-2% of runs); then the cf after it sees, within
WRONG_WAY_M, pictures of places that lie behind its start (:func:`behind_pictures`; on a graph
without positions, or without the map prior, :func:`behind_by_graph`: the places a few cf steps on
from the office's other entrance), turns round on the spot and starts the run afresh.  Where that
other way ends at a dead end (:func:`dead_end_behind`), maybe with no place on it to show the
mistake, a cf stuck before it recognised any picture of its run (other than those on that stretch)
turns round likewise.  A cf run that drove past its target entrance without recognising the
target's picture (stuck at the dead end or a T junction's wall past it, out in the hall at the
corridor's end, or past the junction there, whose own picture it passed; from the graph alone, see
:func:`corridor_end`) turns round there and goes back to the same doors travelled the other way
(:func:`run_back_to`), entering the office from the other side.  Every
activation has a step limit; when the robot is stuck (the image stands still, or the bumper keeps
hitting) it backs off and turns on the spot, at most MAX_RECOVERIES times, before the
activation fails with "no progress".  A picture of a place that the run cannot be near, seen steadily,
makes the executor re-localise at that place when an activation fails and, with ``replan``, plan again
from there with :func:`agent.planner.plan_route` (beyond the paper; at most MAX_REPLANS times).  A
mission never wanders forever: it has a total step budget.  Everything is reported through
``on_event`` (see :mod:`agent.progress`).
"""
from __future__ import annotations

import itertools
import math
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

import networkx as nx
import numpy as np

from agent.graph import Triplet, format_triplet
from agent.observation import Body, Observation
from agent.perception import LandmarkMemory, PlaceDetector
from agent.planner import plan_route
from agent.progress import ActivationEvent, MissionResult, OnEvent
from agent.vocabulary import FAMILY_OF, SUBGOAL_OF

CONTROL_DT = 0.1            # s per control step (the robot's control period; the Body holds each command this long)

# step limits per activation (control steps); cf: per triplet of the run
STEP_LIMIT = {"oo": 300, "io": 200, "oio": 300, "ch": 300, "cc": 200, "cf": 250}
MISSION_STEP_BUDGET = 4000
MAX_REPLANS = 3
SHORT_HOP_M = 2.0                   # neighbouring doors closer than this on the map: see Executor._next_door  # a whole mission, re-plans included

# smoothing windows
PD_WINDOW, PD_NEED = 5, 4           # place type: 4 of the last 5 frames
LM_WINDOW, LM_NEED = 4, 2           # landmark of the target: 2 of the last 4 frames
EDGE_COLUMNS = 2                    # image-region columns at each side that count as "leaving the view"
CF_AHEAD_M = 2.0                    # picture on the wall ahead: metres after first steady detection
CF_EDGE_AFTER_M = 0.7               # metres on after the target's picture reached the image side ...
CF_PAST_DOOR_M, CF_BEFORE_DOOR_M = 0.05, 1.8   # the same for an office picture past / before its door
CF_JUNCTION_EXTRA_M = 1.8           # ... and this much more for a junction arrival (its node lies past its picture)
CF_CARRY_M = {True: 0.0, False: 0.4, None: 0.2}   # ... after the oo saw it pass: picture past / before
                                    # its door / not known (it leaves the view about 0.5 m ahead)
CF_LOST_AFTER_M = 0.8               # metres on after a steadily seen target left the view without reaching the side
LOST_OUTER = 0.3                    # ... "left the view" only if last seen in this outer fraction of the image width
# the map's lengths (graph node x/y: the behavioral graph's metric hint, see corridor_metres) as a prior
# where the robot stands past a cf run's first place when the behavior before it ended there (medians of
# 160 runs on validation buildings: oo settles past its door, chs stops short of the mouth, cc past the
# corner); ccc ends anywhere from 2.5 m before its place to past it, so after ccc there is no prior
CF_START_AHEAD_M = {"ool": 1.4, "oor": 1.4, "chs": -0.8, "chl": 0.15, "chr": 0.15, "ccl": 0.55, "ccr": 0.55}
CF_DOOR_BEFORE_M = 1.0              # an entrance run should end this far before the door (where io starts best)
CF_SHORT_M = 2.5                    # target door nearer than this at the start: its picture is beside/behind the robot
CF_EARLY_M = 1.0                    # a picture trigger that would stop this much before the expected place is wrong
CF_OVERSHOOT_M = 0.2                # nothing recognised this far past the expected place: stop there anyway
BY_ODOMETRY = "odometry: "          # how every "ended_by" of a stop by the map prior begins (reports count them)
WRONG_WAY_M = 4.0                   # within this much cf travel after oo, pictures of doors behind the start ...
BEHIND_M = 2.5                      # ... (more than this behind it along the corridor) seen steadily: oo turned the wrong way
BEHIND_LATERAL_M = 1.5             # ... and within this of its line (a corridor is 2 m wide)
BEHIND_HOPS = (2, 4)               # without positions: cf steps from the office's other entrance (behind_by_graph)
TURN_AROUND_OMEGA = 1.2             # rad/s on the spot, for pi of integrated yaw
OO_TURN_STEPS = 150                 # an oo still in the office (pd) after this many steps turns round once
OVERSHOOT_MIN_M = 2.0               # a run stuck before this much travel has not driven past anything
MAX_OVERSHOOTS = 2                  # turns round after driving past the target's door, per mission
LOST_FRAMES = 3                     # a steadily seen target gone for this many frames: it left the view
OO_AFTER_M, IO_AFTER_M, TURN_AFTER_M = 1.0, 0.9, 1.0
OIO_CORRIDOR_M = 0.6                # oio: metres driven while pd says corridor before the far office counts
OO_MIN_M = 1.0                      # an office is left after at least this much travel
OO_SETTLED = 0.35                   # rad/s: the turn onto the corridor is over when |omega| stays below
TURN_TOL = math.radians(25)
IO_TURN_TOL = math.radians(40)      # io ends only once it has turned (about 90 degrees) towards the door
IO_STILL_STEPS, IO_STILL_SPEED = 10, 0.03   # ... or, in the office, once the net has stopped driving (m/s)
UNEXPECTED_NEED = 5                 # frames (of the last 6) a picture of an unexpected place must be seen
NO_PROGRESS_STEPS = 25              # this many steps with almost no image change: stuck
BUMP_STEPS = 30                     # this many steps in a row against a wall: stuck
MAX_RECOVERIES = 3                  # un-sticking manoeuvres per activation before it counts as failed
UNSTICK_BACK_STEPS, UNSTICK_TURN_STEPS, UNSTICK_OMEGA = 6, 12, 1.2
IMAGE_STILL = 1.5                   # mean absolute gray change (0..255) below which the image "did not change"


@dataclass
class Percept:
    """What perception says about one frame."""
    place_type: str
    landmark: str | None
    score: float
    column: int | None              # region column of the landmark's best-matching region (0..cols-1)


class Senses:
    """pd + lmpd on one frame, with the image column where the recognised picture is.  The column needs
    the per-region match, which LandmarkMemory does not expose, so this reads its keys and slots (the
    same scoring as :meth:`LandmarkMemory.detect`, one query pass per frame)."""

    def __init__(self, pd: PlaceDetector, memory: LandmarkMemory) -> None:
        import torch
        self.pd, self.memory = pd, memory
        self.net = memory.detector.net
        self.cols = int(self.net.grid[1])
        self.keys = torch.from_numpy(np.ascontiguousarray(memory._keys)) if memory.slots else None
        self.slot = torch.from_numpy(memory._slot_place) if memory.slots else None

    def look(self, obs: Observation) -> Percept:
        import torch
        place = self.pd.predict(obs.gray)
        if self.keys is None:
            return Percept(place, None, float("-inf"), None)
        q = self.memory.detector.queries(obs.rgb)                      # (1, R, D)
        with torch.inference_mode():
            alpha = self.net.scores(q, self.keys, self.slot, len(self.memory.places))[0]
            best = int(alpha.argmax())
            score = float(alpha[best])
            if score <= self.memory.detector.unknown_score:
                return Percept(place, None, score, None)
            region = int((q[0] @ self.keys[self.slot == best].T).mean(1).argmax())
        return Percept(place, self.memory.places[best], score, region % self.cols)


@dataclass
class Odometry:
    """Integrated own commands since the activation started (proprioception, not the true pose)."""
    yaw: float = 0.0
    distance: float = 0.0
    steps: int = 0

    last: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def add(self, vx: float, vy: float, omega: float) -> None:
        self.last = (vx, vy, omega)
        self.yaw += omega * CONTROL_DT
        self.distance += math.hypot(vx, vy) * CONTROL_DT
        self.steps += 1


@dataclass
class _Outcome:
    ok: bool
    ended_by: str
    steps: int
    relocalised: tuple[str, str] | None = None   # (graph place, why) perception puts the robot at instead
    stopped: bool = False
    recoveries: int = 0
    overshot: bool = False                        # drove past the target and turned round (see Executor._back_to)


def last_omega(odo: Odometry) -> float:
    return odo.last[2]


def image_changed(gray: np.ndarray, prev: np.ndarray | None) -> tuple[bool, np.ndarray]:
    """Whether the frame ``gray`` differs from the previous one (``prev``, as returned last time; None:
    the first frame) by at least IMAGE_STILL, and what to pass as ``prev`` next: the one test of
    "stuck" shared by the executor and the explorer."""
    small = gray[::4, ::4].astype(np.int16)
    return prev is None or float(np.abs(small - prev).mean()) >= IMAGE_STILL, small


def marks(graph: nx.DiGraph, node: str) -> set[str]:
    """Memory places whose pictures mark graph place ``node`` (entrances: the offices behind their doors),
    with the names that the graph's ``same_picture`` pairs give the same picture (an explored graph:
    one picture written under two names that both stayed, :func:`agent.picture_merge.same_pictures`)."""
    a = graph.nodes[node]
    out = set(a.get("doors", [])) if a.get("kind") == "point" else {node}
    for pair in graph.graph.get("same_picture", ()):
        if out & set(pair):
            out |= set(pair)
    return out


def hangs_past(side: int, direction: str) -> bool:
    """Whether a picture hangs past its door for a robot travelling ``direction`` ("r" or "l"), from
    ``side``: +1 if it hangs past the door in direction ``r``, -1 if before (:func:`sim.tour.picture_sides`)."""
    return side * (1 if direction == "r" else -1) > 0


def same_stop(graph: nx.DiGraph, triplet: Triplet) -> bool:
    """Whether cf ``triplet`` joins two doors that one stop of the robot serves (close doors whose
    pictures pass in the other order or together, see :meth:`agent.guided.GraphRecorder.split`):
    it ends where it starts, and a run to its end may stop at its start's pictures."""
    u, b, v = triplet
    return b == "cf" and graph.has_edge(u, v) and bool(graph.edges[u, v].get("same_stop"))


def corridor_metres(graph: nx.DiGraph, group: list[Triplet]) -> float | None:
    """Length of a cf run on the map: the sum of its places' distances (graph node x/y), or None when
    the graph has no positions.  The behavioral graph's only metric hint; a graph learned by exploring
    would carry what odometry measured along each cf edge."""
    total = 0.0
    for u, _, v in group:
        a, b = graph.nodes[u], graph.nodes[v]
        if "x" not in a or "x" not in b:
            return None
        total += math.hypot(a["x"] - b["x"], a["y"] - b["y"])
    return total


def behind_pictures(graph: nx.DiGraph, start: str) -> set[str]:
    """Pictures of the places more than BEHIND_M behind corridor place ``start`` on its corridor's line
    (doors on either wall, the junction or hall the corridor comes from): a robot that set off the right
    way cannot see them."""
    a = graph.nodes[start]
    if a.get("heading") is None or "x" not in a:
        return set()
    hx, hy = math.cos(a["heading"]), math.sin(a["heading"])
    out: set[str] = set()
    for n, b in graph.nodes(data=True):
        if b.get("kind") == "office" or "x" not in b:
            continue
        dx, dy = b["x"] - a["x"], b["y"] - a["y"]
        if dx * hx + dy * hy < -BEHIND_M and abs(dy * hx - dx * hy) <= BEHIND_LATERAL_M:
            out |= marks(graph, n)
    return out - marks(graph, start)


def behind_by_graph(graph: nx.DiGraph, office: str, start: str, hops: tuple[int, int] = BEHIND_HOPS) -> set[str]:
    """Without node positions: the pictures of the places ``hops`` cf steps along from the office's
    other entrance node (where an oo that turned the wrong way stands, facing that way).  A robot that
    set off the right way from ``start`` does not see them ahead; the nearest door points are left out,
    as a facing door there shows its picture beside the robot either way."""
    out: set[str] = set()
    for _, twin, b in graph.out_edges(office, data="behavior"):
        if FAMILY_OF.get(b) != "oo" or twin == start:
            continue
        frontier = [twin]
        for hop in range(1, hops[1] + 1):
            frontier = [v for u in frontier for _, v, c in graph.out_edges(u, data="behavior") if c == "cf"]
            for v in frontier:
                if hop >= hops[0] or graph.nodes[v].get("kind") != "point":
                    out |= marks(graph, v)
    return out - marks(graph, start)


def cf_chain(graph: nx.DiGraph, node: str, back: bool = False) -> list[str]:
    """The places met following ``cf`` edges on from ``node`` (not itself) to the corridor's end, in
    order (``back``: against the edges, to where the corridor's chain in this direction begins);
    empty when there is no such edge; a cycle (possible only in hand-made graphs) stops it."""
    out: list[str] = []
    here = node
    while True:
        edges = graph.in_edges(here, data="behavior") if back else graph.out_edges(here, data="behavior")
        nxt = [u if back else v for u, v, b in edges if b == "cf"]
        if not nxt or nxt[0] in out or nxt[0] == node:
            return out
        here = nxt[0]
        out.append(here)


def corridor_end(graph: nx.DiGraph, node: str) -> str | None:
    """How the corridor ends past ``node`` in its direction of travel: "dead end" (the last place on
    is a corridor point: nothing but a wall after it), "hall" or "junction" (the kind of the last
    place), None for a cycle."""
    chain = cf_chain(graph, node)
    last = chain[-1] if chain else node
    if any(b == "cf" for _, _, b in graph.out_edges(last, data="behavior")):
        return None
    kind = graph.nodes[last].get("kind")
    return "dead end" if kind == "point" else kind


def dead_end_behind(graph: nx.DiGraph, office: str | None, start: str) -> bool:
    """Whether the other way out of ``office`` (its oo edge that does not lead to ``start``) ends at a
    corridor's dead end: a robot that left that way meets at most the doors on that stretch, then a
    wall.  From the graph alone (no positions)."""
    ways = wrong_ways(graph, office, start)
    return bool(ways) and all(corridor_end(graph, v) == "dead end" for v in ways)


def wrong_ways(graph: nx.DiGraph, office: str | None, start: str) -> list[str]:
    """The entrances that the other ways out of ``office`` lead to (its oo edges not to ``start``)."""
    if office not in graph:
        return []
    return [v for _, v, b in graph.out_edges(office, data="behavior") if FAMILY_OF.get(b) == "oo" and v != start]


def twin(graph: nx.DiGraph, node: str, office: str | None = None) -> str | None:
    """The same entrance for travel the other way along its corridor (where ``office``, if given, an
    office node or its picture's name, is entered from the other side), or None (not an entrance, or
    no such place).  On the ground truth: the point of the same corridor and doors, the other
    direction.  On a learned graph (doors a dict office -> side, no corridors): a point that has the
    node's offices on the other side, the most of them first, then the fewest other doors (a facing
    pair learned as one point one way may have been learned as two the other), and none on the same
    side."""
    a = graph.nodes[node]
    doors = a.get("doors") or []
    if a.get("kind") != "point" or not doors:
        return None
    if a.get("corridor") is not None:
        return next((n for n, b in graph.nodes(data=True)
                     if b.get("kind") == "point" and b.get("corridor") == a["corridor"]
                     and b.get("direction") != a.get("direction") and set(b.get("doors") or []) == set(doors)), None)
    if office is not None and office not in doors:
        office = (graph.nodes[office].get("landmark") if office in graph else None) or office   # by its picture
    if not isinstance(doors, dict):
        return None
    other = {"left": "right", "right": "left"}
    want = {o: other[side] for o, side in doors.items() if side in other}      # each office the other way
    if not want or (office is not None and office not in want):
        return None
    found = []
    for n, b in graph.nodes(data=True):
        theirs = b.get("doors")
        if n == node or b.get("kind") != "point" or not isinstance(theirs, dict):
            continue
        flipped = sum(theirs.get(o) == side for o, side in want.items())
        if (flipped and not any(theirs.get(o) == side for o, side in doors.items())
                and (office is None or theirs.get(office) == want[office])):
            found.append((-flipped, len(theirs), n))
    return min(found)[2] if found else None


def run_back_to(graph: nx.DiGraph, node: str, office: str | None = None) -> list[Triplet] | None:
    """After overshooting entrance ``node`` to the corridor's end and turning round there: the cf run
    from the first place of the other direction to ``node``'s twin (a one-triplet ``<T | cf | T>``
    when the twin is that first place itself), or None when it has no twin."""
    back = twin(graph, node, office)
    if back is None:
        return None
    path = [*reversed(cf_chain(graph, back, back=True)), back]
    if len(path) == 1:
        return [(back, "cf", back)]
    return [(u, "cf", v) for u, v in zip(path, path[1:])]


def enter_from(graph: nx.DiGraph, point: str, office: str) -> Triplet | None:
    """The io from ``point`` into ``office``: the graph's edge, else the one towards the side where
    ``point`` has the office's picture.  A learned twin may lack the edge although its door is
    known: in eval 1000009 exploration reached O7's door point from the hall by chr only, and the
    plans to go there and try the io (from a cf, as io needs) failed; three missions that drove past
    the door on the other side ended in the hall.  (Exploration now adds such an io where the side
    holds one office, ``agent.explore.INFER_KNOWN_IO``; this covers points with two.)"""
    if graph.has_edge(point, office):
        behavior = graph.edges[point, office]["behavior"]
        return (point, behavior, office) if FAMILY_OF.get(behavior) == "io" else None
    doors = graph.nodes[point].get("doors")
    picture = graph.nodes[office].get("landmark") if office in graph else None
    side = doors.get(picture) if isinstance(doors, dict) and picture is not None else None
    return (point, {"left": "iol", "right": "ior"}[side], office) if side in ("left", "right") else None


def group_activations(plan: list[Triplet]) -> list[list[Triplet]]:
    """Runs of consecutive ``cf`` triplets are one activation; every other triplet is its own."""
    out: list[list[Triplet]] = []
    for is_cf, run in itertools.groupby(plan, key=lambda t: t[1] == "cf"):
        out += [list(run)] if is_cf else [[t] for t in run]
    return out


def _turn_angle(behavior: str) -> float:
    return {"left": math.pi / 2, "right": -math.pi / 2}.get(SUBGOAL_OF[behavior], 0.0)


class Executor:
    """Runs plans on a body: ``Executor(body, graph, memory).run(plan, start_place)``."""

    def __init__(self, body: Body, graph: nx.DiGraph, memory: LandmarkMemory, *, weights=None,
                 pd: PlaceDetector | None = None, on_event: OnEvent | None = None,
                 should_stop: Callable[[], bool] | None = None, replan: bool = True,
                 max_steps: int | None = None, picture_sides: dict[str, int] | None = None,
                 map_prior: bool = False, overshoot: bool = True) -> None:
        self.body, self.graph, self.memory = body, graph, memory
        self.picture_sides = dict(picture_sides or {})
        self.weights = weights
        self.senses = Senses(pd if pd is not None else PlaceDetector(), memory)
        self.on_event = on_event or (lambda e: None)
        self.should_stop = should_stop or (lambda: False)
        self.replan = replan
        self.map_prior = map_prior        # use the graph's lengths and positions (cf prior, wrong-way check, next door)
        self.overshoot = overshoot        # turn round after driving past the target's door (see _back_to)
        self.budget = MISSION_STEP_BUDGET if max_steps is None else int(max_steps)
        self.steps = 0
        self._index = 0

    # ---------------------------------------------------------------- mission
    def run(self, plan: list[Triplet], start_place: str) -> MissionResult:
        plan = [tuple(t) for t in plan]
        goal = plan[-1][2] if plan else start_place
        res = MissionResult(plan=list(plan), goal=goal, believed_place=start_place)
        if not plan:
            res.success = True
            return res
        todo, index, hurried, overshoots = group_activations(plan), 0, False, 0
        self._seen: list[tuple[float, Percept]] = []      # (odometry m, percept) of the activation so far
        self._odo = Odometry()
        after: str | None = None          # the behavior that ended where this activation starts
        origin: str | None = None         # ... and the place it started from
        while todo:
            group = todo.pop(0)
            behavior = group[0][1]
            self.on_event(ActivationEvent("start", index, behavior, list(group)))
            self._index = index
            if hurried and behavior == "cf":
                # the door beside the robot's own: the oo before stopped at it (see _next_door)
                out, hurried = _Outcome(True, "next door: already there", 0), False
            elif len(group) == 1 and same_stop(self.graph, group[0]):
                out, hurried = _Outcome(True, "same stop: already there", 0), False
            else:
                # oo hands over early when the next door is its own entrance's (io next) or the one beside it
                hurried = FAMILY_OF[behavior] == "oo" and bool(todo) and (
                    FAMILY_OF[todo[0][0][1]] == "io" or self._next_door(todo[0]))
                before = (self._seen, self._odo.distance) if after in ("ool", "oor") else None
                out = self._activation(group, hurry=hurried, after=after, origin=origin, before=before)
            after, origin = (behavior, group[0][0]) if out.ok else (None, None)
            self.steps += out.steps
            end = ActivationEvent("end", index, behavior, list(group), steps=out.steps, ended_by=out.ended_by,
                                  ok=out.ok, detail=f"{out.recoveries} un-sticking manoeuvres" if out.recoveries else "")
            self.on_event(end)
            res.activations.append(end)
            index += 1
            if out.stopped:
                res.interrupted, res.failure = True, "stopped by the user"
                break
            if out.ok:
                res.executed += group
                res.believed_place = group[-1][2]
                continue
            if out.overshot and overshoots < MAX_OVERSHOOTS:
                back = self._back_to(group, todo, index)
                if back is not None:
                    overshoots += 1
                    todo, after, origin = back, None, None
                    continue
            if out.relocalised is not None and self.replan and res.replans < MAX_REPLANS:
                new = self._replan(*out.relocalised, goal, index)
                if new is not None:
                    res.replans += 1
                    res.believed_place = out.relocalised[0]
                    if not new:               # already there
                        res.success = True
                        break
                    todo = group_activations(new)
                    after = None              # re-localised: where exactly along the corridor is not known
                    continue
            res.failure = f"{out.ended_by} in {behavior}"
            res.believed_place = out.relocalised[0] if out.relocalised else None
            break
        else:
            res.success = res.believed_place == goal
        res.steps = self.steps
        if res.failure is None and not res.success:
            res.failure = f"ended at {res.believed_place}"
        return res

    def _replan(self, here: str, why: str, goal: str, index: int) -> list[Triplet] | None:
        """A new plan from ``here``, where perception says the robot is."""
        from agent.errors import BehavenavError
        self.on_event(ActivationEvent("relocalised", index, place=here, detail=why))
        try:
            new = plan_route(self.graph, here, goal)
        except BehavenavError:
            return None
        self.on_event(ActivationEvent("replan", index, place=here,
                                      detail=" ".join(format_triplet(t) for t in new) or "(already there)"))
        return new

    def _back_to(self, group: list[Triplet], todo: list[list[Triplet]], index: int) -> list[list[Triplet]] | None:
        """The cf ``group`` drove past its target entrance T to the corridor's end and turned round there:
        the rest of the plan from there, a cf run back to T's twin (the same doors, travelled the other
        way) and the io into the office the plan entered from T, now on the other side.  None when the
        plan does not enter an office from T or T has no twin."""
        target = group[-1][2]
        if not todo or todo[0][0][0] != target or FAMILY_OF[todo[0][0][1]] != "io":
            return None
        office = todo[0][0][2]
        run = run_back_to(self.graph, target, office)
        if run is None:
            return None
        enter = enter_from(self.graph, run[-1][2], office)
        if enter is None:
            return None
        new = [run, [enter]] + todo[1:]
        self.on_event(ActivationEvent("replan", index, place=run[0][0],
                                      detail=" ".join(format_triplet(t) for g in new for t in g)))
        return new

    def _where(self, stop: "_StopRule") -> tuple[str, str] | None:
        """Where perception puts a robot whose activation went wrong: at the place of a picture, seen
        steadily, that the run cannot be near (None when there is none)."""
        seen = stop.unexpected_place()
        here = self._place_of_picture(seen) if seen is not None else None
        return (here, f"recognised the picture of {seen}") if here is not None else None

    def _place_of_picture(self, seen: str) -> str | None:
        """Graph place where a robot that sees picture ``seen`` in a corridor stands: the entrance whose
        doors include that office (either direction: the heading is not known, the first one is taken),
        or the junction/hall arrival itself."""
        if seen in self.graph and self.graph.nodes[seen].get("kind") != "office":
            return seen
        for node, a in self.graph.nodes(data=True):
            if a.get("kind") == "point" and seen in a.get("doors", []):
                return node
        return None

    # ---------------------------------------------------------------- one activation
    def _behavior(self, name: str):
        """A fresh run of behavior ``name`` (nets are cached by agent.behaviors; the object is cheap)."""
        from agent.behaviors import load_behavior
        return load_behavior(name, self.weights)

    def _next_door(self, group: list[Triplet]) -> bool:
        """A one-triplet cf to a neighbouring door (at most SHORT_HOP_M away on the map) that is entered
        next.  Right after leaving an office, oo would settle past that door; instead it hands over to
        the io as soon as the robot is out in the corridor, and the cf is skipped."""
        if len(group) != 1 or group[0][1] != "cf" or not self.map_prior:
            return False
        v = group[0][2]
        into_office = any(self.graph.nodes[w].get("kind") == "office" for w in self.graph.successors(v))
        metres = corridor_metres(self.graph, group)
        return into_office and metres is not None and metres <= SHORT_HOP_M

    def _activation(self, group: list[Triplet], hurry: bool = False, after: str | None = None,
                    origin: str | None = None, before: tuple[list, float] | None = None) -> _Outcome:
        behavior = group[0][1]
        fam = FAMILY_OF[behavior]
        beh = self._behavior(behavior)
        limit = STEP_LIMIT[fam] * (len(group) if fam == "cf" else 1)
        stop = _StopRule(self, group, hurry, after, origin, before)
        odo = Odometry()
        self._seen, self._odo = [], odo        # what this activation sees, for the one after it
        still = bumps = recoveries = 0
        turned_in_office = False
        prev: np.ndarray | None = None
        obs = self.body.observe()
        while True:
            if self.should_stop():
                return _Outcome(False, "stopped", odo.steps, stopped=True)
            if odo.steps >= limit:
                return _Outcome(False, "timeout", odo.steps, relocalised=self._where(stop),
                                recoveries=recoveries)
            if (fam == "oo" and not turned_in_office and not recoveries and odo.steps >= OO_TURN_STEPS
                    and stop.onset is None and stop._steady("office")):
                turned_in_office = True
                # still inside after this long, moving (not stuck: that is what un-sticking is for): the
                # net is dithering, most often facing away from the door; half a turn shows it the room
                # the other way
                self._turn_around(odo, group[0][0], f"still in the office after {OO_TURN_STEPS} steps",
                                  "not out yet")
                beh.reset()
                obs, prev = self.body.observe(), None
                continue
            if self.steps + odo.steps >= self.budget:
                return _Outcome(False, "mission step budget spent", odo.steps)
            seen = self.senses.look(obs)
            self._seen.append((odo.distance, seen))
            verdict = stop.update(seen, odo)
            if stop.wrong_way:
                obs, prev = self._turn_round_and_restart(odo, stop, beh, group, after), None
                continue
            if stop.overshot:
                return self._overshot(odo, group, "at the junction at the corridor's end" if stop.junction
                                      else "in the hall at the corridor's end")
            if verdict is not None:
                ok, why = verdict
                return _Outcome(ok, why, odo.steps, relocalised=None if ok else self._where(stop),
                                recoveries=recoveries)
            vx, vy, om = beh.act(obs.gray)
            fb = self.body.act(vx, vy, om)
            odo.add(vx, vy, om)
            obs = self.body.observe()
            changed, prev = image_changed(obs.gray, prev)
            still = 0 if changed else still + 1
            bumps = bumps + 1 if fb.collided else 0
            if still >= NO_PROGRESS_STEPS or bumps >= BUMP_STEPS:
                if stop.stuck_wrong_way():
                    obs, prev = self._turn_round_and_restart(odo, stop, beh, group, after,
                                                             "at a dead end, no picture of the run recognised"), None
                    still = bumps = 0
                    continue
                if stop.stuck_overshot(odo):
                    return self._overshot(odo, group, "at the dead end")
                if recoveries >= MAX_RECOVERIES:
                    return _Outcome(False, "no progress", odo.steps, relocalised=self._where(stop),
                                    recoveries=recoveries)
                recoveries += 1
                self._unstick(odo, recoveries)
                beh.reset()
                still = bumps = 0
                prev = None
                obs = self.body.observe()

    def _turn_round_and_restart(self, odo: Odometry, stop: "_StopRule", beh, group: list[Triplet], after: str | None,
                                why: str = "pictures of doors behind it ahead") -> Observation:
        """The oo before this cf left the wrong way: turn round, start the run and the behavior afresh;
        the first frame from there."""
        self._turn_around(odo, group[0][0], why)
        stop.turned_around(odo, after)
        beh.reset()
        return self.body.observe()

    def _overshot(self, odo: Odometry, group: list[Triplet], where: str) -> _Outcome:
        """The run passed its target's door without recognising its picture: turn round (the executor
        goes back, see _back_to)."""
        target = group[-1][2]
        self._turn_around(odo, target, f"{where}, {target}'s picture not recognised on the way",
                          "drove past it")
        return _Outcome(False, f"drove past {target} ({where})", odo.steps, overshot=True)

    def _turn_around(self, odo: Odometry, place: str, why: str, what: str = "facing the wrong way") -> None:
        """Half a turn on the spot (integrated yaw), after the oo before this cf turned the wrong way
        (or the run drove past its target)."""
        self.on_event(ActivationEvent("relocalised", self._index, place=place,
                                      detail=f"{what} ({why}); turning round"))
        turned = 0.0
        while turned < math.pi:
            self.body.act(0.0, 0.0, TURN_AROUND_OMEGA)
            odo.add(0.0, 0.0, TURN_AROUND_OMEGA)
            turned += TURN_AROUND_OMEGA * CONTROL_DT

    def _unstick(self, odo: Odometry, k: int) -> None:
        """Stuck (the image stands still or the bumper keeps hitting): back off a little and turn on the
        spot, the other way each time, then let the behavior start afresh from the new view."""
        turn = UNSTICK_OMEGA if k % 2 else -UNSTICK_OMEGA
        for vx, om, n in ((-0.3, 0.0, UNSTICK_BACK_STEPS), (0.0, turn, UNSTICK_TURN_STEPS)):
            for _ in range(n):
                self.body.act(vx, 0.0, om)
                odo.add(vx, 0.0, om)


class _StopRule:
    """When an activation is done, from smoothed percepts and own odometry (see the module docstring)."""

    def __init__(self, ex: Executor, group: list[Triplet], hurry: bool = False, after: str | None = None,
                 origin: str | None = None, before: tuple[list, float] | None = None) -> None:
        g = self.graph = ex.graph
        self.hurry = hurry
        self.behavior = group[0][1]
        self.fam = FAMILY_OF[self.behavior]
        self.target = group[-1][2]
        self.kind = g.nodes[self.target].get("kind")
        self.cols = ex.senses.cols
        self.types: deque[str] = deque(maxlen=PD_WINDOW)
        self.hits: deque[bool] = deque(maxlen=LM_WINDOW)
        self.recent: deque[str | None] = deque(maxlen=UNEXPECTED_NEED + 1)
        self.targets = marks(g, self.target)
        if same_stop(g, group[-1]):           # the last door's picture may pass first: the one before marks it too
            self.targets |= marks(g, group[-1][0])
        # pictures the run may legitimately show: every place on it, and the target's surroundings
        near = {group[0][0]} | {v for _, _, v in group}
        for n in list(near):
            near |= set(g.successors(n)) | set(g.predecessors(n))
        self.expected: set[str] = set()
        for n in near:
            self.expected |= marks(g, n)
            if g.nodes[n].get("kind") in ("junction", "hall"):       # all pictures of that junction/hall
                jid = g.nodes[n].get("junction") or g.nodes[n].get("hall")
                self.expected |= {m for m, a in g.nodes(data=True)
                                  if (a.get("junction") or a.get("hall")) == jid and a.get("kind") in ("junction", "hall")}
        # on the wall ahead (junction arrival where the corridor does not go on) or beside the robot
        self.ahead = self.kind == "junction" and not any(b == "ccc" for _, _, b in g.out_edges(self.target, data="behavior"))
        self.seen_target = False
        self.trigger: tuple[float, str] | None = None     # (odometry distance to stop at, why)
        self.sides, self.direction = ex.picture_sides, g.nodes[self.target].get("direction")
        self.edge_after = CF_EDGE_AFTER_M + (CF_JUNCTION_EXTRA_M if self.kind == "junction" else 0.0)
        self.first_at: float | None = None
        self.lost = 0
        self.swaps = 0                     # frames since the target was lost that show another picture where it was
        self.onset: float | None = None
        self.left_office = False
        self.streak: float | None = None
        self.omegas: deque[float] = deque(maxlen=3)
        self.still = 0
        self.saw_hall = False
        self.last_column: int | None = None
        self.first_column: int | None = None      # where the target's picture was first seen (see _drifted_out)
        # the map's prior for a cf run: metres of own odometry to where it should end (None: unknown)
        self.aim: float | None = None
        self.short = False
        metres = corridor_metres(g, group) if self.fam == "cf" and self.kind != "hall" and ex.map_prior else None
        if metres is not None and after in CF_START_AHEAD_M:
            self._set_prior(metres - CF_START_AHEAD_M[after])
        self.metres = metres
        # after oo: pictures of doors well behind the start; seen steadily ahead, the robot faces the wrong way
        self.behind: set[str] = set()
        if self.fam == "cf" and after in ("ool", "oor"):
            if ex.map_prior and "x" in g.nodes[group[0][0]]:
                self.behind = behind_pictures(g, group[0][0]) - self.targets
            elif origin in g:          # the graph alone: what the run may show is never "behind"
                self.behind = behind_by_graph(g, origin, group[0][0]) - self.expected
        self.wrong_way = False
        # after oo: the office's other way out ends in a dead end with no place on it; stuck there before
        # any picture of the run was recognised, the oo turned the wrong way (see dead_end_behind)
        self.dead_end_behind = self.fam == "cf" and after in ("ool", "oor") and dead_end_behind(g, origin, group[0][0])
        self.start_marks = marks(g, group[0][0])
        wrong: set[str] = set()            # pictures on the stretch to that dead end
        if self.dead_end_behind:
            for v in wrong_ways(g, origin, group[0][0]):
                wrong |= set().union(*(marks(g, n) for n in [v, *cf_chain(g, v)]))
        beyond = cf_chain(g, self.target) if self.fam == "cf" else []     # the corridor's places past the target
        on = [n for t in group for n in t[::2]] + beyond
        self.run_marks = set().union(*(marks(g, n) for n in on)) - self.start_marks - wrong
        self.run_pictures = 0              # frames that showed a picture of the run (not the start's, not the wrong way's)
        # overshoot: a run to an entrance that goes on past it to a dead end, a hall or a junction without
        # having recognised the target's picture drove past it (see Executor._back_to)
        end = corridor_end(g, self.target) if self.fam == "cf" and self.kind == "point" else None
        last = (beyond or [self.target])[-1]
        if end == "junction" and not any(b == "ccc" for _, _, b in g.out_edges(last, data="behavior")):
            end = "dead end"               # a T: the wall ahead stops the robot as a dead end does
        self.overshoot = end if end in ("dead end", "hall", "junction") and ex.overshoot and twin(g, self.target) else None
        self.junction = last if self.overshoot == "junction" else None
        self.junction_hits: deque[bool] = deque(maxlen=LM_WINDOW)
        self.junction_at: float | None = None      # odometry where the robot is past that junction
        self.corridor_seen = False
        self.overshot = False
        if self.fam == "cf" and self.kind == "point" and len(group) == 1 and before is not None:
            self._carry(*before)          # only for the first place on: a farther one is seen from afar

    def _carry(self, log: list[tuple[float, Percept]], end: float) -> None:
        """``log``: (odometry m, percept) of the oo that ended where this cf starts, ``end`` its final
        odometry.  The target's picture seen steadily there and last at the image side of its own door
        (left for an iol door): the door is beside the start, its picture will not come into view."""
        hits = [(d, p) for d, p in log if p.landmark in self.targets]
        if len(hits) < 2 * LM_NEED:
            return
        d, p = hits[-1]
        side = next((b for _, v, b in self.graph.out_edges(self.target, data="behavior") if v == p.landmark), None)
        if side not in ("iol", "ior") or p.column is None:
            return
        if not (p.column < EDGE_COLUMNS if side == "iol" else p.column >= self.cols - EDGE_COLUMNS):
            return
        self.seen_target, self.first_at = True, 0.0
        self._propose(max(0.0, CF_CARRY_M[self._past_door(p.landmark)] - (end - d)),
                      f"landmark {p.landmark} passed while leaving the office")

    def _set_prior(self, ahead: float) -> None:
        """``ahead``: metres from the robot to the run's last place along the corridor."""
        self.short = self.kind == "point" and ahead <= CF_SHORT_M
        self.aim = max(0.0, ahead - (CF_DOOR_BEFORE_M if self.kind == "point" else 0.0))

    def turned_around(self, odo: "Odometry", after: str) -> None:
        """The robot turned round after ``odo.distance`` metres the wrong way: it now stands that much
        plus the oo's usual overshoot before the run's first place; start the run afresh from there."""
        self.behind, self.wrong_way, self.trigger = set(), False, None
        self.dead_end_behind = False
        self.recent.clear()
        self._forget_target()
        if self.metres is not None and after in CF_START_AHEAD_M:
            self._set_prior(self.metres + CF_START_AHEAD_M[after] + 2 * odo.distance)
        else:
            self.aim = None

    def _steady(self, place_type: str) -> bool:
        return sum(t == place_type for t in self.types) >= PD_NEED

    def unexpected_place(self) -> str | None:
        """A picture seen steadily in the last frames that the run cannot be near, if any."""
        if len(self.recent) < UNEXPECTED_NEED:
            return None
        vals = [p for p in self.recent if p is not None]
        if not vals:
            return None
        top = max(set(vals), key=vals.count)
        return top if vals.count(top) >= UNEXPECTED_NEED and top not in self.expected else None

    def stuck_wrong_way(self) -> bool:
        """Stuck at what can only be the dead end behind the office just left: the oo turned the wrong way."""
        return self.dead_end_behind and not self.seen_target and self.run_pictures < LM_NEED

    def stuck_overshot(self, odo: Odometry) -> bool:
        """Stuck, after OVERSHOOT_MIN_M of travel, at the dead end past the target, whose picture was
        never recognised (not the dead end behind the office just left: see stuck_wrong_way)."""
        return (self.overshoot == "dead end" and not self.seen_target and odo.distance >= OVERSHOOT_MIN_M
                and not self.stuck_wrong_way())

    def update(self, seen: Percept, odo: Odometry) -> tuple[bool, str] | None:
        self.types.append(seen.place_type)
        self.recent.append(seen.landmark)
        if seen.landmark in self.run_marks:
            self.run_pictures += 1
        fam = self.fam
        if fam == "cf":
            return self._cf(seen, odo)
        if fam == "oo":
            self.omegas.append(abs(last_omega(odo)))
            if self.onset is None and self._steady("corridor") and odo.distance >= OO_MIN_M:
                self.onset = odo.distance
            elif self.onset is not None and not self._steady("corridor"):
                self.onset = None                     # a glimpse of the corridor through the door
            if self.hurry and self.onset is not None:
                return True, "pd corridor (next door)"
            if (self.onset is not None and odo.distance - self.onset >= OO_AFTER_M
                    and max(self.omegas) <= OO_SETTLED):
                return True, "pd corridor, turn settled"
            return None
        if fam in ("io", "oio"):
            if fam == "oio" and not self.left_office:
                # out in the corridor: a run of corridor frames while driving on (a glimpse of the
                # corridor through the door, turning on the spot, is not enough)
                if seen.place_type != "corridor":
                    self.streak = None
                elif self.streak is None:
                    self.streak = odo.distance
                self.left_office = self.streak is not None and odo.distance - self.streak >= OIO_CORRIDOR_M
                return None
            turned = fam == "oio" or abs(odo.yaw - _turn_angle(self.behavior)) <= IO_TURN_TOL
            self.saw_hall = self.saw_hall or self._steady("hall")
            if self.onset is None and self._steady("office") and turned:
                self.onset = odo.distance
            if self.onset is None:
                return None
            # the net stops where it thinks it is inside: a short office would otherwise never give IO_AFTER_M
            # (but not after a steady hall: facing a hall's wall at arm's length, pd may say office)
            self.still = self.still + 1 if math.hypot(odo.last[0], odo.last[1]) < IO_STILL_SPEED else 0
            if odo.distance - self.onset >= IO_AFTER_M:
                return True, "pd office"
            if self.still >= IO_STILL_STEPS and not self.saw_hall:
                return True, "pd office, stopped there"
            return None
        # ch*, cc*: the intended turn done, then out in the exit corridor
        want = _turn_angle(self.behavior)
        turned = abs(odo.yaw - want) <= TURN_TOL
        if fam == "ch" and self.onset is None and self._steady("hall"):
            self.onset = odo.distance           # remember that the hall was reached
        if turned and self._steady("corridor") and (fam == "cc" or self.onset is not None):
            if self.first_at is None:
                self.first_at = odo.distance
            if odo.distance - self.first_at >= TURN_AFTER_M:
                return True, "turned, pd corridor"
        return None

    def _edge_after(self, picture: str) -> float:
        """Metres to go on once ``picture`` reached the image side: for an office picture, less when it
        hangs past its door (the door is already close) than before it (when the presenter said so)."""
        past = self._past_door(picture) if self.kind == "point" else None
        if past is None:
            return self.edge_after
        return CF_PAST_DOOR_M if past else CF_BEFORE_DOOR_M

    def _past_door(self, picture: str) -> bool | None:
        """Whether office picture ``picture`` hangs past its door in this run's direction (None: not
        known): what the target door point learned by exploring says (``picture_past``, see
        :data:`agent.explore.PICTURE_PAST`), else what the presenter said."""
        learned = self.graph.nodes[self.target].get("picture_past") or {}
        if picture in learned:
            return bool(learned[picture])
        if picture not in self.sides:
            return None
        return hangs_past(self.sides[picture], self.direction)

    def _cf(self, seen: Percept, odo: Odometry) -> tuple[bool, str] | None:
        if self.kind == "hall":
            if self._steady("hall") or sum(t == "hall" for t in list(self.types)[-3:]) >= 3:
                return True, "pd hall"
            return None
        if self.overshoot == "hall" and not self.seen_target:
            # out of the corridor into the hall at its end: the target's door lies behind
            self.corridor_seen = self.corridor_seen or self._steady("corridor")
            if self.corridor_seen and self._steady("hall"):
                self.overshot = True
                return None
        if self.overshoot == "junction" and not self.seen_target:
            # the junction's own picture (on the right-hand wall before it, the corridor goes on) passed
            # at the image side: past the junction, where a junction run would stop, the door lies behind
            hit = seen.landmark == self.junction
            self.junction_hits.append(hit)
            if (self.junction_at is None and hit and sum(self.junction_hits) >= LM_NEED and seen.column is not None
                    and seen.column >= self.cols - EDGE_COLUMNS):
                self.junction_at = odo.distance + CF_EDGE_AFTER_M + CF_JUNCTION_EXTRA_M
            if self.junction_at is not None and odo.distance >= self.junction_at:
                self.overshot = True
                return None
        if self.aim is not None:
            # the map's prior: a door nearer than the camera can show its picture, or nothing recognised
            # well past where the run should end (a missed picture): stop by odometry
            if self.short and self.trigger is None and odo.distance >= self.aim:
                return True, BY_ODOMETRY + "the door is near (its picture out of view)"
            if odo.distance >= self.aim + CF_OVERSHOOT_M and (self.trigger is None or self.trigger[0] > odo.distance):
                return True, BY_ODOMETRY + "past the expected place, picture not recognised"
        if self.behind and odo.distance <= WRONG_WAY_M and seen.landmark in self.behind:
            if sum(p in self.behind for p in self.recent) >= UNEXPECTED_NEED - 1:
                self.wrong_way = True
                return None
        hit = seen.landmark in self.targets
        self.hits.append(hit)
        if hit:
            self.last_column = seen.column
            if self.first_column is None:
                self.first_column = seen.column
        steady = sum(self.hits) >= LM_NEED
        if steady and not self.seen_target:
            self.seen_target, self.first_at = True, odo.distance
        if not self.seen_target:
            return None
        if self.ahead:
            if odo.distance - self.first_at >= CF_AHEAD_M:
                return True, f"landmark {self.target} ahead"
            return None
        if self.trigger is None:
            at_edge = seen.column is not None and (seen.column < EDGE_COLUMNS or seen.column >= self.cols - EDGE_COLUMNS)
            if hit and at_edge and steady:
                self._propose(odo.distance + self._edge_after(seen.landmark), f"landmark {seen.landmark} at the image side")
            self.lost = 0 if hit else self.lost + 1
            if hit:
                self.swaps = 0
            elif (seen.landmark is not None and seen.column is not None and self.last_column is not None
                  and abs(seen.column - self.last_column) <= 1):
                self.swaps += 1
                if self.swaps >= LM_NEED:
                    # another place's picture just where the target's was: it was that one, misrecognised
                    self._forget_target()
                    return None
            if self.trigger is None and self.lost >= LOST_FRAMES:
                outer = self.last_column is not None and min(self.last_column, self.cols - 1 - self.last_column) < LOST_OUTER * self.cols
                if outer and self._drifted_out():
                    self._propose(odo.distance + CF_LOST_AFTER_M, "landmark left the view")
                else:                          # a recognition drop-out in mid-image, or of a picture far
                    self._forget_target()      # ahead that stood still in the image: not gone, wait for it
        if self.trigger is not None and odo.distance >= self.trigger[0]:
            return True, self.trigger[1]
        return None

    def _drifted_out(self) -> bool:
        """Whether the target's picture moved towards the image side it was last seen at since it was
        first seen: a picture being passed does; one far down the corridor stays put (val 26 3: a
        picture two doors on, lost for four frames at column 2 where it had been all along, stopped the
        run at the wrong door)."""
        if self.first_column is None or self.last_column is None:
            return False
        left = self.last_column < self.cols / 2
        return (self.first_column - self.last_column if left else self.last_column - self.first_column) >= 1

    def _propose(self, at: float, why: str) -> None:
        """Stop at odometry ``at`` for reason ``why`` unless the map says that is far too early (a
        picture of the target seen from a neighbouring door, or a false recognition)."""
        if self.aim is not None and at < self.aim - CF_EARLY_M:
            self._forget_target()
            return
        self.trigger = (at, why)

    def _forget_target(self) -> None:
        """Wait for the target's picture to be recognised steadily again (from scratch)."""
        self.seen_target, self.lost, self.swaps = False, 0, 0
        self.first_column = None
        self.hits.clear()
