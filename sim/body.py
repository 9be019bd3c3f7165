"""The simulated robot as the executor sees it: a :class:`agent.observation.Body` over a World.

:class:`SimBody` renders one camera frame per :meth:`observe` and moves the World per :meth:`act`.  It
records the true trajectory (for map PNGs and scoring by the caller, who owns the World), but nothing
of it is reachable through the Body interface: ``observe`` returns images, ``act`` a collision flag.
"""
from __future__ import annotations

import cv2
import numpy as np

from agent.observation import Feedback, Observation
from sim.world import World


class SimBody:
    """Implements :class:`agent.observation.Body` on a :class:`sim.world.World`."""

    def __init__(self, world: World) -> None:
        self._world = world
        self._trajectory: list[tuple[float, float]] = [tuple(world.pose()[:2])]
        self._collisions = 0
        self._frame: Observation | None = None   # the frame of the current pose, rendered once

    # ---------------------------------------------------------------- Body
    def observe(self) -> Observation:
        if self._frame is None:
            rgb = self._world.camera()
            self._frame = Observation(rgb, cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY))
        return self._frame

    def act(self, vx: float, vy: float, omega: float) -> Feedback:
        r = self._world.step(vx, vy, omega)
        self._frame = None
        self._collisions += bool(r.collided)
        self._trajectory.append((float(r.pose[0]), float(r.pose[1])))
        return Feedback(bool(r.collided))

    # ---------------------------------------------------------------- caller side (not part of Body)
    def true_trajectory(self) -> list[tuple[float, float]]:
        """Every (x, y) the robot stood at, from where the body was made: for PNGs and scoring only."""
        return list(self._trajectory)

    def true_pose(self) -> tuple[float, float, float]:
        """The robot's true pose: for scoring by the caller only."""
        return tuple(self._world.pose())

    @property
    def collisions(self) -> int:
        return self._collisions

    def observe_array(self) -> np.ndarray:
        """The current RGB frame (convenience for front ends' ``:view``)."""
        return self.observe().rgb
