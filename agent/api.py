"""The Python API: a building, a robot in it, and missions given in English or as a place.

    from agent.api import Building, Robot
    robot = Robot(Building.generate(seed=0), start="O1")
    mission = robot.follow("Leave the office and turn left. Office 4 is the second door on the right.")
    mission.plan, mission.activations, mission.trajectory, mission.reached, mission.why
    robot.go_to("O8")

The REPL, transcripts and the demo are thin layers over this module, so they all judge a mission the
same way: the executor says where it *believes* it is; the simulator (which owns the World) says where
the robot *really* is, and a mission is reached only when the true pose is where the plan leads.
"""
from __future__ import annotations

import importlib
import importlib.util
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import networkx as nx

from agent.errors import BehavenavError
from agent.graph import Triplet, load_graph
from agent.progress import ActivationEvent, MissionResult, OnEvent
from sim.locate import true_place

#: executors a robot can be driven by; "auto" is the vision executor where it is installed
EXECUTORS = ("auto", "vision", "expert")

ShouldStop = Callable[[], bool]


class DirectionError(BehavenavError):
    """A direction that cannot be parsed or grounded: the robot does not move."""


def vision_available() -> bool:
    """Whether the vision-only executor (:func:`agent.missions.run_mission`) is installed."""
    try:
        return importlib.util.find_spec("agent.missions") is not None and \
            hasattr(importlib.import_module("agent.missions"), "run_mission")
    except ImportError:
        return False


def one_thread() -> None:
    """Torch on one thread: the behavior nets are tiny (milliseconds a frame), and more threads only
    fight the renderer and other jobs for cores.  The command-line front ends call this."""
    import torch
    torch.set_num_threads(1)


def resolve_executor(name: str) -> str:
    """"auto" -> "vision" where it exists, else "expert"; an unknown name is a clear error."""
    if name not in EXECUTORS:
        raise BehavenavError(f"unknown executor {name!r}; accepted: {', '.join(EXECUTORS)}")
    if name == "auto":
        return "vision" if vision_available() else "expert"
    if name == "vision" and not vision_available():
        raise BehavenavError("the vision executor (agent.missions) is not installed yet; use executor 'expert'")
    return name


# ------------------------------------------------------------------------------------------------
# buildings
# ------------------------------------------------------------------------------------------------

@dataclass
class Building:
    """A floor plan (to drive in; None for a graph alone) and the behavioral graph the robot plans on."""
    graph: nx.DiGraph
    floor: object | None = None          # sim.floorplan.FloorPlan
    seed: int | None = None
    offices: int | None = None
    source: str = "generated"

    @classmethod
    def generate(cls, seed: int = 0, offices: int = 16) -> "Building":
        """The building ``sim.floorplan.generate(seed, offices)`` with its ground-truth graph."""
        from agent.ground_truth import behavioral_graph
        from sim.floorplan import generate
        floor = generate(seed, offices=offices)
        return cls(behavioral_graph(floor), floor, seed, offices)

    @classmethod
    def load(cls, path: str | Path, seed: int | None = None, offices: int | None = None) -> "Building":
        """A graph file as the robot's map.  The world to drive in is the building of ``seed`` (default:
        the seed recorded in the graph, as ``behavenav world --graph-out`` writes it); without any seed
        the building can plan but not drive."""
        graph = load_graph(path)
        seed = graph.graph.get("seed") if seed is None else seed
        offices = graph.graph.get("offices", 16) if offices is None else offices
        floor = None
        if seed is not None:
            from sim.floorplan import generate
            floor = generate(int(seed), offices=int(offices))
        return cls(graph, floor, None if seed is None else int(seed), int(offices), source=str(path))

    def describe(self) -> str:
        """One line: what this building is."""
        if self.floor is None:
            return f"graph {self.source}: {self.graph.number_of_nodes()} places, {self.graph.number_of_edges()} " \
                   "triplets (no building to drive in)"
        f = self.floor
        w, h = f.size
        halls = len(f.halls)
        return (f"seed {self.seed}: {len(f.offices)} offices, {len(f.corridors)} corridors, {len(f.junctions)} "
                f"junction{'s' if len(f.junctions) != 1 else ''}, {halls} hall{'s' if halls != 1 else ''}, "
                f"{w:.0f} m x {h:.0f} m" + ("" if self.source == "generated" else f" (graph from {self.source})"))

    def offices_ids(self) -> list[str]:
        return [n for n, k in self.graph.nodes(data="kind") if k == "office"]


# ------------------------------------------------------------------------------------------------
# missions
# ------------------------------------------------------------------------------------------------

@dataclass
class Mission:
    """One mission: what was asked, the plan, the executor's report and the simulator's verdict."""
    direction: str
    plan: list[Triplet]
    goal: str
    result: MissionResult
    executor: str
    notes: list[str] = field(default_factory=list)
    reached: bool = False        # the true pose is where the plan leads (judged by the simulator)
    why: str = ""                # one line: why it was reached or not

    @property
    def activations(self) -> list[ActivationEvent]:
        return self.result.activations

    @property
    def trajectory(self) -> list[tuple[float, float]]:
        return self.result.trajectory

    @property
    def believed_place(self) -> str | None:
        return self.result.believed_place

    @property
    def true_place(self) -> str | None:
        return self.result.true_place


def _expert_mission(floor, graph: nx.DiGraph, plan: list[Triplet], pose, *, start_place: str,
                    on_event: OnEvent | None, should_stop: ShouldStop | None, seed: int) -> tuple[MissionResult, tuple]:
    """Drive ``plan`` with the expert (:func:`sim.oracle.run_plan`), reported in the executors' shape.

    The expert reads the true pose: it is the yardstick, not how behavenav navigates.  It is asked for one
    activation at a time so that ``should_stop`` is polled between activations."""
    from sim.oracle import group_activations, run_plan
    result = MissionResult(plan=list(plan), goal=plan[-1][2] if plan else start_place,
                           believed_place=start_place, trajectory=[tuple(pose[:2])])
    for k, group in enumerate(group_activations(plan)):
        if should_stop and should_stop():
            result.interrupted, result.failure = True, "stopped by the user"
            break
        behavior = group[0][1]
        if on_event:
            on_event(ActivationEvent("start", k, behavior, list(group)))
        try:
            run = run_plan(floor, graph, group, pose, seed=seed + k)
        except BehavenavError as exc:      # a triplet the building does not have (a hand-made graph)
            end = ActivationEvent("end", k, behavior, list(group), 0, f"not in this building: {exc}", False)
            ok, steps = False, 0
        else:
            act = run.activations[-1]
            ok, steps = run.success, sum(a.steps for a in run.activations)
            result.trajectory += [tuple(p) for p in run.trajectory[1:]]
            pose = run.final_pose
            end = ActivationEvent("end", k, behavior, list(group), steps, "expert at the goal pose" if ok
                                  else f"expert failed at {act.triplets[-1][2]}", ok)
        result.activations.append(end)
        result.steps += steps
        if on_event:
            on_event(end)
        if not ok:
            result.failure = f"{behavior} failed"
            result.believed_place = None
            break
        result.executed += group
        result.believed_place = group[-1][2]
    else:
        result.success = True
    return result, pose


class Robot:
    """A robot standing in a building, following directions one mission at a time.

    ``executor``: "vision" (camera images only, :mod:`agent.missions`), "expert" (ground truth, the
    yardstick) or "auto" (vision where installed).  The World is made on the first mission."""

    def __init__(self, building: Building, start: str = "O1", *, executor: str = "auto", gui: bool = False,
                 seed: int = 0):
        self.building = building
        self.executor = resolve_executor(executor) if building.floor is not None else "none"
        self.gui, self.seed = gui, seed
        self._world = None
        self._memory = None
        self.missions: list[Mission] = []
        self.reset(start)

    # ---------------------------------------------------------------- state
    @property
    def graph(self) -> nx.DiGraph:
        return self.building.graph

    def reset(self, start: str | None = None) -> None:
        """Put the robot back in an office (``start``, default the last start), at its centre."""
        start = getattr(self, "start", "O1") if start is None else start
        if start not in self.graph or self.graph.nodes[start].get("kind") != "office":
            offices = self.building.offices_ids()
            raise BehavenavError(f"the robot must start in an office of this building, got {start!r}; "
                                 f"offices: {', '.join(offices[:8])}{' ...' if len(offices) > 8 else ''}")
        self.start = start
        self.place: str | None = start           # where the robot believes it is
        self.pose = None
        self.trajectory: list[tuple[float, float]] = []
        if self.building.floor is not None:
            x, y = self.building.floor.office(start).rect.center
            self.pose = (x, y, 0.0)
            self.trajectory = [(x, y)]
            if self._world is not None:
                self._world.reset_robot(*self.pose)

    def where(self) -> tuple[str | None, str | None]:
        """(believed place, true place); the true place is None without a building to drive in."""
        if self.building.floor is None:
            return self.place, None
        return self.place, true_place(self.building.floor, self._true_graph(), self.pose)

    def _true_graph(self) -> nx.DiGraph:
        if not hasattr(self, "_gt"):
            from agent.ground_truth import behavioral_graph
            self._gt = behavioral_graph(self.building.floor) if self.building.source != "generated" \
                else self.graph
        return self._gt

    def world(self):
        """The PyBullet World (made on first use), its robot at the current pose."""
        if self.building.floor is None:
            raise BehavenavError("this building is a graph only: there is no world to drive in "
                                 "(load it with a seed, e.g. --seed 0)")
        if self._world is None:
            from sim.world import World
            self._world = World(self.building.floor, gui=self.gui)
            self._world.reset_robot(*self.pose)
        return self._world

    def close(self) -> None:
        if self._world is not None:
            self._world.close()
            self._world = None

    def __enter__(self) -> "Robot":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ---------------------------------------------------------------- planning
    def translate(self, direction: str) -> dict:
        """Parse and ground ``direction`` from where the robot believes it is (raises DirectionError)."""
        from grammar.translate import translate
        if self.place is None:
            raise DirectionError("the robot does not know where it is (a mission failed); reset it to its start office (:reset, Robot.reset())")
        text = " ".join(direction.split())
        if not text:
            raise DirectionError("say where to go, e.g. \"leave the office and turn left\"")
        found = translate(text, self.graph, self.place, explain=True)
        if found["error"]:
            raise DirectionError(found["error"])
        if not found["plan"]:
            raise DirectionError(f"the robot is already there ({found['goal']}): nothing to do")
        return found

    def plan_to(self, place: str) -> list[Triplet]:
        """The plan with the fewest activations from the believed place to ``place``."""
        from agent.planner import plan_route
        if self.place is None:
            raise DirectionError("the robot does not know where it is (a mission failed); reset it to its start office (:reset, Robot.reset())")
        try:
            return plan_route(self.graph, self.place, place)
        except BehavenavError as exc:
            raise DirectionError(str(exc)) from None

    # ---------------------------------------------------------------- missions
    def follow(self, direction: str, *, on_event: OnEvent | None = None,
               should_stop: ShouldStop | None = None) -> Mission:
        """Follow a direction in English; DirectionError (robot does not move) if it cannot be followed."""
        found = self.translate(direction)
        plan = [tuple(t) for t in found["plan"]]
        return self.run(plan, direction=direction, notes=list(found.get("notes") or []),
                        on_event=on_event, should_stop=should_stop)

    def go_to(self, place: str, *, on_event: OnEvent | None = None,
              should_stop: ShouldStop | None = None) -> Mission:
        """Go to a place id (``O8``) along the plan with the fewest activations."""
        plan = self.plan_to(place)
        if not plan:
            raise DirectionError(f"the robot is already at {place}: nothing to do")
        return self.run(plan, direction=f":go {place}", on_event=on_event, should_stop=should_stop)

    def run(self, plan: list[Triplet], *, direction: str = "", notes: list[str] | None = None,
            on_event: OnEvent | None = None, should_stop: ShouldStop | None = None) -> Mission:
        """Execute a triplet plan from the robot's pose; updates the believed place, pose and trajectory."""
        plan = [tuple(t) for t in plan]
        world = self.world()
        start_place = self.place
        if self.executor == "vision":
            from agent.missions import build_memory, run_mission
            if self._memory is None:
                self._memory = build_memory(world, self.graph)
            world.reset_robot(*self.pose)
            result = run_mission(world, self.graph, plan, start_place=start_place, memory=self._memory,
                                 on_event=on_event, should_stop=should_stop)
            self.pose = tuple(world.pose())
            if not result.trajectory:
                result.trajectory = [tuple(self.trajectory[-1])]
        else:
            result, self.pose = _expert_mission(self.building.floor, self._true_graph(), plan, self.pose,
                                                start_place=start_place, on_event=on_event,
                                                should_stop=should_stop, seed=self.seed + len(self.missions))
            world.reset_robot(*self.pose)
        result.true_place = true_place(self.building.floor, self._true_graph(), self.pose)
        self.place = result.believed_place
        self.trajectory += [tuple(p) for p in result.trajectory[1:]]
        mission = Mission(direction, plan, plan[-1][2], result, self.executor, notes or [])
        mission.reached, mission.why = self._verdict(mission)
        self.missions.append(mission)
        return mission

    def _verdict(self, m: Mission) -> tuple[bool, str]:
        """Reached or not, judged by the simulator on the true pose, and why in one line."""
        from sim.episodes import success
        r = m.result
        u, b, v = m.plan[-1]
        gt = self._true_graph()
        there = gt.has_edge(u, v) and gt.edges[u, v]["behavior"] == b and \
            success(b, self.building.floor, self.pose, (u, v), gt)
        if r.interrupted:
            return False, f"stopped by the user; the robot is really at {r.true_place}"
        if there and r.success:
            return True, f"reached {m.goal}"
        if r.success:    # the executor believes it arrived, the world disagrees
            return False, f"the executor believes it reached {m.goal}, but the robot is really at {r.true_place}"
        last = r.activations[-1] if r.activations else None
        cause = r.failure or "the executor gave up"
        if last is not None and last.ended_by and last.ended_by not in cause:
            cause += f" ({last.behavior} ended by {last.ended_by})"
        return False, cause if "really at" in cause else f"{cause}; the robot is really at {r.true_place}"

    # ---------------------------------------------------------------- pictures
    def save_map(self, path: str | Path, title: str | None = None) -> Path:
        """Top-down map with the trajectory so far."""
        from sim.map_png import save_map_png
        if self.building.floor is None:
            raise BehavenavError("this building is a graph only: there is no floor plan to draw")
        return save_map_png(self.building.floor, path, graph=self.graph, trajectory=self.trajectory or None,
                            title=title)

    def save_view(self, path: str | Path, scale: int = 3) -> Path:
        """The robot's camera frame now."""
        from sim.world import save_view_png
        world = self.world()
        world.reset_robot(*self.pose)
        return save_view_png(world, path, scale=scale)
