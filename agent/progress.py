"""What a running mission reports: one shape for the CLI, the REPL, transcripts and the Python API.

An executor (the vision-only one in :mod:`agent.executor`, or the expert in :mod:`sim.oracle`) calls
``on_event(ActivationEvent)`` as each behavior activation starts and ends, and when it re-localises or
re-plans; a mission ends with a :class:`MissionResult`.  Consecutive ``cf`` triplets are one activation.
Fields may be added; these ones are the contract the front ends rely on.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from agent.graph import Triplet

#: kinds of :class:`ActivationEvent`
EVENT_KINDS = ("start", "end", "relocalised", "replan")


@dataclass
class ActivationEvent:
    """One report of a running mission.

    ``kind`` "start": ``behavior`` and ``triplets`` are about to run.  "end": they stopped after
    ``steps`` control steps because of ``ended_by`` (e.g. "landmark O9", "pd office", "timeout",
    "no progress", "stopped"), ``ok`` says whether the executor believes it reached ``triplets[-1][2]``.
    "relocalised": perception recognised ``place`` (``detail`` says how).  "replan": a new plan from
    ``place`` (``detail`` holds it in the paper's notation).
    """
    kind: str
    index: int                     # activation number in the mission, from 0
    behavior: str = ""
    triplets: list[Triplet] = field(default_factory=list)
    steps: int = 0
    ended_by: str = ""
    ok: bool | None = None
    place: str | None = None
    detail: str = ""


OnEvent = Callable[[ActivationEvent], None]


@dataclass
class MissionResult:
    """How a mission went.  ``believed_place`` is where the executor thinks it is (from perception);
    ``true_place`` where the simulator says the robot is (filled in by the caller that owns the world,
    never read by the executor); ``trajectory`` is recorded by the world, not by the executor."""
    plan: list[Triplet]
    goal: str
    activations: list[ActivationEvent] = field(default_factory=list)   # the "end" events, in order
    executed: list[Triplet] = field(default_factory=list)              # triplets believed done
    believed_place: str | None = None
    true_place: str | None = None
    success: bool = False
    failure: str | None = None      # a short cause, e.g. "timeout in cf", "lost", "stopped by the user"
    steps: int = 0
    replans: int = 0
    interrupted: bool = False
    trajectory: list[tuple[float, float]] = field(default_factory=list)
