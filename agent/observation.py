"""What the executor may know of the robot: its camera and its own commands, nothing else.

The vision-only executor (:mod:`agent.executor`) receives a :class:`Body`.  A body answers two calls:
:meth:`Body.observe` gives the current camera image (an :class:`Observation`), :meth:`Body.act` sends
one control period of velocities and says whether the bumper hit something (a :class:`Feedback`).
There is no pose anywhere in this interface, so an executor written against it cannot read the true
pose even by accident; the simulator's implementation is :class:`sim.body.SimBody`, which records the
true trajectory for scoring and pictures on the caller's side.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Observation:
    """One camera frame: ``rgb`` (120, 160, 3) uint8 and the same image as ``gray`` (120, 160) uint8."""
    rgb: np.ndarray
    gray: np.ndarray


@dataclass(frozen=True)
class Feedback:
    """What the robot feels after one control period: whether a wall stopped or deflected it."""
    collided: bool


@runtime_checkable
class Body(Protocol):
    """A robot as the executor sees it."""

    def observe(self) -> Observation:
        """The current camera image."""
        ...

    def act(self, vx: float, vy: float, omega: float) -> Feedback:
        """Hold robot-frame velocities (m/s, m/s, rad/s) for one control period."""
        ...
