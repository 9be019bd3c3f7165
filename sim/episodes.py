"""Behavior episodes: where an expert demonstration of each behavior starts and ends, and whether a
run of the behavior (expert or learned) ended where it should.

Every episode is drawn from an edge of the ground-truth behavioral graph, so its meaning is the edge's:
``oor`` from office O3 to entrance EO3r starts anywhere in O3 with any heading and ends in the corridor
past the door heading in direction ``r``.  :func:`success` is the semantic yardstick that learned
behaviors are scored with later; it looks at the final pose only, through the plan's regions and the
target node, never at the route the expert happened to take.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import networkx as nx
import numpy as np

from agent.errors import BehavenavError
from agent.ground_truth import START_OFFSET, behavioral_graph
from agent.vocabulary import BEHAVIORS, FAMILY_OF, SUBGOAL_OF, SUBGOALS, check_behavior
from sim.expert import Rollout, run_expert
from sim.floorplan import CORRIDOR_WIDTH, HALL_HALF, WALL_THICKNESS, Corridor, FloorPlan, Office
from sim.kinematics import Pose, clearance, wrap_angle
from sim.planner import plan_route
from sim.robot import ROBOT_RADIUS
from sim.spline import SmoothPath, smooth

HALF = CORRIDOR_WIDTH / 2
HEADING_TOL = math.pi / 4      # success: final heading within this of the intended direction
INSIDE = 1.5                   # m: how far into an office the expert goes when entering
START_CLEARANCE = ROBOT_RADIUS + 0.15  # office starts keep at least this from every wall


@dataclass(frozen=True)
class Episode:
    """One demonstration task.  ``subgoal`` is the one-hot over SUBGOALS (left, right, straight)."""
    behavior: str
    edge: tuple[str, str]
    start: Pose
    goal: Pose
    subgoal: tuple[float, ...]
    seed: int


@dataclass
class Demonstration:
    episode: Episode
    route: list[tuple[float, float]]
    path: SmoothPath
    rollout: Rollout
    success: bool


def subgoal_one_hot(behavior: str) -> tuple[float, ...]:
    return tuple(1.0 if g == SUBGOAL_OF[check_behavior(behavior)] else 0.0 for g in SUBGOALS)


# ---------------------------------------------------------------------------------------------
# geometry
# ---------------------------------------------------------------------------------------------

def _along(c: Corridor, x: float, y: float) -> tuple[float, float]:
    """(s, lateral) of a world point in corridor ``c``'s frame (inverse of ``Corridor.point``)."""
    return (x, y - c.c) if c.axis == "x" else (y, c.c - x)


def _sign(direction: str) -> int:
    return 1 if direction == "r" else -1


def _s_range(c: Corridor) -> tuple[float, float]:
    """The stretch of ``c`` that is corridor proper: outside junctions and halls, inside dead-end stubs."""
    lims = []
    for end, s, inward in ((c.ends[0], c.s0, 1), (c.ends[1], c.s1, -1)):
        kind = end[0]
        reach = {"junction": HALF + START_OFFSET, "hall": HALL_HALF + START_OFFSET}.get(kind, -(HALF - 0.5))
        lims.append(s + inward * reach)
    return lims[0], lims[1]


def _node_corridor(plan: FloorPlan, g: nx.DiGraph, node: str) -> tuple[Corridor, str, float]:
    """Corridor, direction and axis position of a corridor-point node (``Ckd``, ``EOkd``)."""
    a = g.nodes[node]
    return plan.corridor(a["corridor"]), a["direction"], float(a["s"])


def _arrival_corridor(plan: FloorPlan, g: nx.DiGraph, node: str) -> Corridor:
    """The corridor by which a junction/hall arrival node (``J2s``, ``H1w``) is reached."""
    a = g.nodes[node]
    if a["kind"] == "junction":
        arms = next(j for j in plan.junctions if j.id == a["junction"]).arms
    else:
        arms = next(h for h in plan.halls if h.id == a["hall"]).exits
    return plan.corridor(arms[a["side"]])


def _office_region(plan: FloorPlan, office: Office) -> int:
    return 2 + plan.offices.index(office)


def _inside_pose(office: Office) -> Pose:
    """``INSIDE`` metres through the door, facing into the office."""
    nx_, ny_ = office.door.normal
    return (office.door.x - nx_ * INSIDE, office.door.y - ny_ * INSIDE, math.atan2(-ny_, -nx_))


def _office_start(plan: FloorPlan, office: Office, rng: np.random.Generator) -> Pose:
    """A uniformly random pose inside ``office`` at least START_CLEARANCE from its walls, any heading."""
    r, m = office.rect, WALL_THICKNESS / 2 + START_CLEARANCE
    for _ in range(100):
        x, y = rng.uniform(r.x0 + m, r.x1 - m), rng.uniform(r.y0 + m, r.y1 - m)
        if clearance(plan, np.array([[x, y]]))[0] >= START_CLEARANCE:
            return (float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
    raise BehavenavError(f"no free start pose found in {office.id}")


def _corridor_pose(c: Corridor, direction: str, s: float, lateral: float = 0.0, dheading: float = 0.0) -> Pose:
    x, y = c.point(s, lateral)
    return (float(x), float(y), wrap_angle(c.heading(direction) + dheading))


def _jitter(rng: np.random.Generator) -> tuple[float, float]:
    """Lateral offset (m) and heading offset (rad) of a corridor start: not every demo starts centred."""
    return float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-math.radians(15), math.radians(15)))


# ---------------------------------------------------------------------------------------------
# samplers, one per behavior family: (plan, graph, edge, rng) -> (start, goal)
# ---------------------------------------------------------------------------------------------

def _sample_oo(plan, g, edge, rng):
    office = plan.office(edge[0])
    c, direction, _ = _node_corridor(plan, g, edge[1])
    sign = _sign(direction)
    lo, hi = _s_range(c)
    limit = (hi - office.door.s) if sign > 0 else (office.door.s - lo)
    d = min(float(rng.uniform(1.0, 2.0)), limit)
    return _office_start(plan, office, rng), _corridor_pose(c, direction, office.door.s + sign * d)


def _sample_cf(plan, g, edge, rng):
    c, direction, s_u = _node_corridor(plan, g, edge[0])
    s_v, _ = _along(c, g.nodes[edge[1]]["x"], g.nodes[edge[1]]["y"])
    ahead = min(0.3, 0.3 * abs(s_v - s_u))
    lat, dh = _jitter(rng)
    start = _corridor_pose(c, direction, s_u + _sign(direction) * float(rng.uniform(0.0, ahead)), lat, dh)
    return start, _corridor_pose(c, direction, s_v)


#: io starts: from IO_PAST m past the door node to IO_BEFORE m before it (along the travel direction),
#: lateral +-IO_LATERAL m, heading +-IO_HEADING.  This is where the executor's cf really hands over (it
#: stops when the door's picture reaches the image side): in 200 vision missions io started from 0.65 m
#: past the door to more than 2.3 m before it, not just at the 0.5-2.0 m the first sampler covered.
IO_PAST, IO_BEFORE = 0.5, 2.5
IO_LATERAL, IO_HEADING = 0.4, math.radians(25)
#: io starts *for evaluation*: (min, max) metres before the door, where today's executor hands over.  In
#: the val missions 20x5 seed 0, 95 of 98 io activations started 0-2 m before the door with the map prior
#: and 87 of 93 without it (median 1.0 m both ways; CF_DOOR_BEFORE_M aims there).  Training keeps the
#: wide range above, and ``eval behaviors --io-starts wide`` still measures it.
IO_HANDOVER = (0.0, 2.0)
IO_WIDE = (-IO_PAST, IO_BEFORE)
NEIGHBOUR_DOOR = 2.5   # m: another door this close along the same corridor makes an io edge "hard"
FACING_DOOR = 0.6      # m: a door on the other side this close along the corridor faces the target's


def _sample_io(plan, g, edge, rng, window=IO_WIDE):
    c, direction, s_u = _node_corridor(plan, g, edge[0])
    sign = _sign(direction)
    lo, hi = _s_range(c)
    back = float(rng.uniform(*window))
    s = min(max(s_u - sign * back, lo), hi)
    lat = float(rng.uniform(-IO_LATERAL, IO_LATERAL))
    dh = float(rng.uniform(-IO_HEADING, IO_HEADING))
    return _corridor_pose(c, direction, s, lat, dh), _inside_pose(plan.office(edge[1]))


def io_hardness(plan: FloorPlan, office_id: str) -> int:
    """How many ways entering ``office_id`` from its corridor is easy to confuse: +1 if a door on the
    other side faces its door (within FACING_DOOR along the corridor: the left/right subgoal alone
    decides), +1 if another door lies within NEIGHBOUR_DOOR along the same corridor (the next door is
    in view too).  0, 1 or 2."""
    o = plan.office(office_id)
    others = [p for p in plan.offices if p.door.corridor == o.door.corridor and p.id != o.id]
    facing = [p for p in others if abs(p.door.s - o.door.s) <= FACING_DOOR and p.door.normal != o.door.normal]
    near = [p for p in others if abs(p.door.s - o.door.s) <= NEIGHBOUR_DOOR and p not in facing]
    return int(bool(facing)) + int(bool(near))


def _sample_oio(plan, g, edge, rng):
    return _office_start(plan, plan.office(edge[0]), rng), _inside_pose(plan.office(edge[1]))


def _sample_turn(plan, g, edge, rng):
    """ch* and cc*: from just before the hall/junction, out into the chosen exit corridor."""
    a = g.nodes[edge[0]]
    arm = _arrival_corridor(plan, g, edge[0])
    s_a, _ = _along(arm, a["x"], a["y"])
    arm_dir = "r" if abs(wrap_angle(arm.heading("r") - a["heading"])) < 0.1 else "l"
    lat, dh = _jitter(rng)
    start = _corridor_pose(arm, arm_dir, s_a - _sign(arm_dir) * float(rng.uniform(0.0, 1.0)), lat, dh)
    c, direction, s_v = _node_corridor(plan, g, edge[1])
    return start, _corridor_pose(c, direction, s_v + _sign(direction) * 1.0)


_SAMPLERS = {"oo": _sample_oo, "cf": _sample_cf, "io": _sample_io, "oio": _sample_oio,
             "ch": _sample_turn, "cc": _sample_turn}


def edges_of(graph: nx.DiGraph, behavior: str) -> list[tuple[str, str]]:
    """The graph's edges labelled ``behavior``, in the graph's (deterministic) order."""
    check_behavior(behavior)
    return [(u, v) for u, v, b in graph.edges(data="behavior") if b == behavior]


def sample_episode(plan: FloorPlan, behavior: str, seed: int = 0, graph: nx.DiGraph | None = None,
                   edge: tuple[str, str] | None = None, hard_edges: float = 1.0,
                   io_window: tuple[float, float] = IO_WIDE) -> Episode:
    """A random episode of ``behavior`` on ``plan`` (on ``edge`` if given, else on a random such edge).

    Edges are drawn uniformly; with ``hard_edges`` W > 1 (training data only: datagen ``--hard-edges``,
    DAgger) an ``iol``/``ior`` edge weighs ``1 + (W - 1) * io_hardness`` instead of 1.  ``io_window``:
    (min, max) metres before the door of an io start (default the wide training range; evaluation uses
    :data:`IO_HANDOVER`).

    Same plan, behavior and seed: same episode.  ValueError for an unknown behavior (the message lists
    the vocabulary); BehavenavError when the plan has no edge of that behavior.
    """
    check_behavior(behavior)
    g = behavioral_graph(plan) if graph is None else graph
    edges = edges_of(g, behavior)
    key = [seed, BEHAVIORS.index(behavior)]
    if edge is None:
        if not edges:
            raise BehavenavError(f"this plan (seed {plan.seed}) has no {behavior!r} edge; "
                                 f"pick a plan with one or another behavior of: {' '.join(BEHAVIORS)}")
        if hard_edges < 1:
            raise BehavenavError(f"hard_edges must be >= 1, got {hard_edges}")
        if hard_edges == 1 or FAMILY_OF[behavior] != "io":
            edge = edges[int(np.random.default_rng(key + [0]).integers(len(edges)))]
        else:   # training data: io edges next to a facing or neighbouring door weigh more
            w = np.array([1.0 + (hard_edges - 1.0) * io_hardness(plan, v) for _, v in edges])
            edge = edges[int(np.random.default_rng(key + [0]).choice(len(edges), p=w / w.sum()))]
    elif tuple(edge) not in edges:
        raise BehavenavError(f"edge {edge!r} is not a {behavior!r} edge of this plan")
    # poses from their own stream: the same edge and seed give the same episode, chosen or drawn
    rng = np.random.default_rng(key + [1])
    if FAMILY_OF[behavior] == "io":
        lo, hi = (float(v) for v in io_window)
        if not -IO_PAST - 1.0 <= lo <= hi <= IO_BEFORE + 1.0:
            raise BehavenavError(f"io_window must be (min, max) metres before the door with "
                                 f"{-IO_PAST - 1.0} <= min <= max <= {IO_BEFORE + 1.0}, got {io_window!r}")
        start, goal = _sample_io(plan, g, tuple(edge), rng, (lo, hi))
    else:
        start, goal = _SAMPLERS[FAMILY_OF[behavior]](plan, g, tuple(edge), rng)
    return Episode(behavior, (edge[0], edge[1]), start, goal, subgoal_one_hot(behavior), seed)


def sample_episodes(plan: FloorPlan, behavior: str, n: int, seed: int = 0,
                    graph: nx.DiGraph | None = None) -> list[Episode]:
    """``n`` episodes with seeds ``seed``, ``seed + 1``, ..."""
    g = behavioral_graph(plan) if graph is None else graph
    return [sample_episode(plan, behavior, seed + k, g) for k in range(n)]


# ---------------------------------------------------------------------------------------------
# success
# ---------------------------------------------------------------------------------------------

def _in_corridor(plan: FloorPlan, c: Corridor, direction: str, pose: Pose, s_ref: float,
                 lo: float, hi: float, hall_ok: bool = False) -> bool:
    """In corridor ``c`` (not an office; not a hall unless ``hall_ok``), between ``lo`` and ``hi`` metres
    past ``s_ref`` in the travel direction, facing that direction within HEADING_TOL."""
    x, y, th = pose
    if plan.place_type_at(x, y) not in (("corridor", "hall") if hall_ok else ("corridor",)):
        return False
    s, lat = _along(c, x, y)
    if abs(lat) > HALF or not (c.s0 - HALF <= s <= c.s1 + HALF):
        return False
    progress = (s - s_ref) * _sign(direction)
    return lo <= progress <= hi and abs(wrap_angle(th - c.heading(direction))) <= HEADING_TOL


def _in_office(plan: FloorPlan, office: Office, pose: Pose) -> bool:
    """Inside ``office`` with the whole body past the door line."""
    x, y, _ = pose
    depth = -((x - office.door.x) * office.door.normal[0] + (y - office.door.y) * office.door.normal[1])
    return plan.region_at(x, y) == _office_region(plan, office) and depth >= ROBOT_RADIUS + 0.1


def success(behavior: str, plan: FloorPlan, final_pose: Pose, edge: tuple[str, str],
            graph: nx.DiGraph | None = None) -> bool:
    """Did a run of ``behavior`` along ``edge`` end where the behavior means it to?

    * ``oor``/``ool``: in the edge's corridor, 0.5-4 m past the door in the chosen direction, facing it;
    * ``cf``: in the corridor within 1 m (less on short stretches) of the next decision point, facing on;
    * ``iol``/``ior``/``oio``: inside the target office, past the door;
    * ``ch*``/``cc*``: out of the hall/junction in the chosen exit corridor (up to 3.5 m), facing along it.
    Headings count within 45 degrees.
    """
    check_behavior(behavior)
    g = behavioral_graph(plan) if graph is None else graph
    u, v = edge
    if not g.has_edge(u, v) or g.edges[u, v]["behavior"] != behavior:
        raise BehavenavError(f"edge {edge!r} is not a {behavior!r} edge of this plan")
    fam = FAMILY_OF[behavior]
    pose = tuple(float(p) for p in final_pose)
    if fam == "oo":
        office = plan.office(u)
        c, direction, _ = _node_corridor(plan, g, v)
        return _in_corridor(plan, c, direction, pose, office.door.s, 0.5, 4.0)
    if fam == "cf":
        c, direction, s_u = _node_corridor(plan, g, u)
        s_v, _ = _along(c, g.nodes[v]["x"], g.nodes[v]["y"])
        tol = min(1.0, 0.45 * abs(s_v - s_u))
        # a cf that ends at a hall mouth may stop a little way into the hall
        return _in_corridor(plan, c, direction, pose, s_v, -tol, tol, hall_ok=g.nodes[v]["kind"] == "hall")
    if fam in ("io", "oio"):
        return _in_office(plan, plan.office(v), pose)
    c, direction, s_v = _node_corridor(plan, g, v)      # ch*, cc*
    return _in_corridor(plan, c, direction, pose, s_v, -ROBOT_RADIUS, 3.5)


# ---------------------------------------------------------------------------------------------
# the whole demonstration
# ---------------------------------------------------------------------------------------------

def demonstrate(plan: FloorPlan, episode: Episode, graph: nx.DiGraph | None = None,
                **planner_options) -> Demonstration:
    """Plan (RRT*), smooth (spline) and drive (expert) ``episode``; score the end with :func:`success`."""
    g = behavioral_graph(plan) if graph is None else graph
    route = plan_route(plan, episode.start[:2], episode.goal[:2], seed=episode.seed, **planner_options)
    path = smooth(plan, route)
    rollout = run_expert(plan, episode.start, path, goal_heading=episode.goal[2])
    ok = rollout.reached and success(episode.behavior, plan, rollout.final_pose, episode.edge, g)
    return Demonstration(episode, route, path, rollout, ok)
