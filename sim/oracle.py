"""Run a triplet plan with the expert: the ground-truth yardstick for the learned executor.

The oracle reads the true pose and the true floor plan, so it is *not* how behavenav navigates; it
shows what a perfect set of behaviors would do with a plan, and gives demos and benchmarks an upper
bound to compare the vision-based executor with.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable

import networkx as nx

from agent.graph import Triplet
from sim.episodes import Pose, demonstrate, sample_episode
from sim.floorplan import FloorPlan


@dataclass
class Activation:
    """One behavior activation: consecutive ``cf`` triplets are one activation."""
    behavior: str
    triplets: list[Triplet]
    steps: int = 0
    success: bool = False


@dataclass
class OracleRun:
    activations: list[Activation] = field(default_factory=list)
    trajectory: list[tuple[float, float]] = field(default_factory=list)
    final_pose: Pose = (0.0, 0.0, 0.0)
    success: bool = False


def group_activations(plan: list[Triplet]) -> list[list[Triplet]]:
    """Split a plan into activations: runs of ``cf`` are merged."""
    groups: list[list[Triplet]] = []
    for t in plan:
        if groups and t[1] == "cf" and groups[-1][-1][1] == "cf":
            groups[-1].append(t)
        else:
            groups.append([t])
    return groups


def run_plan(floor: FloorPlan, graph: nx.DiGraph, plan: list[Triplet], start: Pose, *, seed: int = 0,
             on_activation: Callable[[Activation, str], None] | None = None) -> OracleRun:
    """Drive ``plan`` from ``start`` with the expert, one triplet at a time; stop at the first failure.

    ``on_activation(activation, event)`` is called with event "start" and "end" for live progress.
    """
    run = OracleRun(trajectory=[start[:2]], final_pose=start)
    pose = start
    for k, group in enumerate(group_activations(plan)):
        act = Activation(group[0][1], group)
        if on_activation:
            on_activation(act, "start")
        act.success = True
        for u, b, v in group:
            ep = dataclasses.replace(sample_episode(floor, b, seed=seed + k, graph=graph, edge=(u, v)), start=pose)
            demo = demonstrate(floor, ep, graph)
            act.steps += len(demo.rollout.steps)
            run.trajectory += [p[:2] for p, _ in demo.rollout.steps] + [demo.rollout.final_pose[:2]]
            pose = demo.rollout.final_pose
            if not demo.success:
                act.success = False
                break
        run.activations.append(act)
        if on_activation:
            on_activation(act, "end")
        if not act.success:
            break
    run.final_pose = pose
    run.success = all(a.success for a in run.activations) and len(run.activations) == len(group_activations(plan))
    return run
