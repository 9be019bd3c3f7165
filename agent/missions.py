"""Missions: a plan (or a goal) executed by vision in a World, scored against the truth.

    from agent.missions import run_mission
    result = run_mission(world, graph, "O9", start_place="O1", start_pose=pose, on_event=print)

This is the caller's side, the one that owns the World: it wraps the World in a
:class:`sim.body.SimBody`, hands only that Body to :class:`agent.executor.Executor` (which never sees a
pose), and afterwards fills ``MissionResult.true_place`` (from :func:`sim.locate.true_place`) and
``trajectory`` (recorded by the body).  ``success`` is the truth: the robot really is at the goal.
Used by ``behavenav go``, ``behavenav eval missions``, the REPL and the Python API alike.
"""
from __future__ import annotations

import weakref
from typing import Callable

import networkx as nx

from agent.errors import BehavenavError
from agent.graph import Triplet, format_triplet
from agent.perception import LandmarkMemory, PlaceDetector
from agent.planner import check_place, plan_route
from agent.progress import MissionResult, OnEvent

_PD: dict[str, PlaceDetector] = {}
_MEMORIES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def build_memory(world_or_plan, graph: nx.DiGraph | None = None, **options) -> LandmarkMemory:
    """The building's landmark memory from a guided tour (:func:`sim.tour.build_memory`)."""
    from sim.tour import build_memory as tour
    return tour(world_or_plan, graph, **options)


def _memory_for(world, graph) -> LandmarkMemory:
    """One tour per World (re-used by later missions in the same World)."""
    mem = _MEMORIES.get(world)
    if mem is None:
        mem = _MEMORIES[world] = build_memory(world, graph)
    return mem


def place_detector(weights=None) -> PlaceDetector:
    key = str(weights)
    if key not in _PD:
        _PD[key] = PlaceDetector(weights)
    return _PD[key]


def check_plan(graph: nx.DiGraph, plan: list[Triplet], start_place: str) -> list[Triplet]:
    """``plan`` as a list of triplets if it is a walk on ``graph`` from ``start_place``, else a clear error."""
    out: list[Triplet] = []
    here = start_place
    for k, t in enumerate(plan):
        if len(t) != 3:
            raise BehavenavError(f"plan step {k + 1} is not a triplet (from, behavior, to): {t!r}")
        u, b, v = (str(x) for x in t)
        if u != here:
            raise BehavenavError(f"plan step {k + 1} {format_triplet((u, b, v))} starts at {u}, but the robot "
                                 f"would be at {here}: a plan must be a walk")
        check_place(graph, u)
        check_place(graph, v)
        if not graph.has_edge(u, v) or graph.edges[u, v].get("behavior") != b:
            got = graph.edges[u, v].get("behavior") if graph.has_edge(u, v) else None
            raise BehavenavError(f"plan step {k + 1} {format_triplet((u, b, v))} is not an edge of the graph"
                                 + (f" (that edge is {got})" if got else f" ({u} has no edge to {v})"))
        out.append((u, b, v))
        here = v
    return out


def resolve_plan(graph: nx.DiGraph, plan_or_goal, start_place: str) -> list[Triplet]:
    """A checked plan from a list of triplets, or the fewest-activation plan to a goal place name."""
    check_place(graph, start_place, "start place")
    if isinstance(plan_or_goal, str):
        return plan_route(graph, start_place, plan_or_goal)
    return check_plan(graph, list(plan_or_goal), start_place)


def run_mission(world, graph: nx.DiGraph, plan, *, start_place: str, memory: LandmarkMemory | None = None,
                on_event: OnEvent | None = None, should_stop: Callable[[], bool] | None = None,
                weights=None, replan: bool = True, max_steps: int | None = None,
                start_pose=None, pd: PlaceDetector | None = None, map_prior: bool = False,
                picture_sides: dict[str, int] | None = None) -> MissionResult:
    """Execute ``plan`` (triplets, or a goal place: planned with fewest activations) by vision.

    ``start_pose`` (x, y, yaw), if given, puts the robot there first; otherwise it starts where it
    stands (a REPL session goes on from the last mission).  ``memory`` defaults to a guided tour of
    this World (made once per World).  ``weights``: folder of behavior weight files (default shipped).
    ``map_prior=True``: the executor also uses the graph's lengths and positions (not perception alone).
    ``picture_sides``: which side of its door each office picture hangs (default: what a guided tour
    of this World says, :func:`sim.tour.picture_sides`; ``{}``: nothing known, as after exploring).
    """
    from agent.executor import Executor
    from sim.body import SimBody
    from sim.locate import true_place
    triplets = resolve_plan(graph, plan, start_place)
    if start_pose is not None:
        world.reset_robot(*start_pose)
    mem = memory if memory is not None else _memory_for(world, graph)
    body = SimBody(world)
    if picture_sides is None:
        from sim.tour import picture_sides as tour_sides
        picture_sides = tour_sides(world.plan)
    ex = Executor(body, graph, mem, weights=weights, pd=pd or place_detector(), on_event=on_event,
                  should_stop=should_stop, replan=replan, max_steps=max_steps,
                  picture_sides=picture_sides, map_prior=map_prior)
    res = ex.run(triplets, start_place)
    res.trajectory = body.true_trajectory()
    res.true_place = true_place(world.plan, graph, body.true_pose())
    goal = res.goal
    believed_ok = res.success
    res.success = res.true_place == goal and not res.interrupted
    if believed_ok and not res.success:
        res.failure = f"believed at {goal}, really at {res.true_place}"
    elif res.success:
        res.failure = None
    return res
