"""The expert driver: turns a smoothed route into velocity commands, one per CONTROL_DT.

Its commands are what the behaviors learn to imitate, so they are meant to look like a careful
person driving a holonomic base: face the way you go (rotate on the spot first when the route starts
behind you -- ``oo`` episodes start with any heading), track the route with the body aligned
to the tangent a little ahead, slow down for bends and for the goal, and finally turn on the spot to
the goal heading.  Everything runs through :func:`sim.kinematics.integrate`, so it needs no PyBullet.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.floorplan import FloorPlan
from sim.kinematics import Command, Pose, integrate, wrap_angle
from sim.robot import CONTROL_DT, MAX_OMEGA, MAX_VX, MAX_VY
from sim.spline import SmoothPath

FEED_AHEAD = 0.1       # m ahead along the route: whose tangent gives the direction of travel
K_TRACK = 2.0          # 1/s, pull towards the closest route point
HEADING_AHEAD = 0.5    # m ahead along the route: whose tangent the body faces
FACE_LIMIT = math.radians(50)   # the body faces at most this far from the direction of travel
TURN_ENTER = math.radians(60)   # heading error that makes the expert stop and turn on the spot ...
TURN_EXIT = math.radians(15)    # ... until the error is this small again
K_HEADING = 2.5        # 1/s, heading gain (K * CONTROL_DT well below 1: no overshoot)
DECEL = 0.8            # m/s^2 used to slow down for the goal
POS_TOL = 0.1          # m: the goal position is reached
HEADING_TOL = math.radians(6)   # rad: the goal heading is reached


class Expert:
    """Stateful tracker of one :class:`SmoothPath`; call :meth:`command` once per control period."""

    def __init__(self, path: SmoothPath, goal_heading: float | None = None) -> None:
        self.path = path
        self.goal_heading = goal_heading
        self.k = 0                    # index of the closest route sample; only moves forward
        self.turning = False
        self.done = False
        ds = np.diff(path.s)
        dh = np.abs(np.diff(np.unwrap(path.heading)))
        self._curv = np.append(np.where(ds > 1e-9, dh / np.maximum(ds, 1e-9), 0.0), 0.0)
        self._window = max(2, int(round(1.0 / max(float(np.median(ds)) if len(ds) else 1.0, 1e-3))))

    def _index_at(self, s: float) -> int:
        return min(int(np.searchsorted(self.path.s, s)), len(self.path.s) - 1)

    def command(self, pose: Pose) -> Command:
        """Velocities (vx, vy, omega) in the robot frame for the next period; sets ``done`` at the goal."""
        x, y, th = pose
        p = self.path
        end = p.xy[-1]
        hi = min(len(p.s), self.k + self._window)
        d2 = np.sum((p.xy[self.k:hi] - (x, y)) ** 2, axis=1)
        self.k += int(np.argmin(d2))
        remaining = p.length - float(p.s[self.k])
        to_end = math.hypot(end[0] - x, end[1] - y)

        if remaining < 2 * POS_TOL and to_end < POS_TOL:      # at the goal: turn to its heading
            if self.goal_heading is None:
                self.done = True
                return (0.0, 0.0, 0.0)
            err = wrap_angle(self.goal_heading - th)
            if abs(err) < HEADING_TOL:
                self.done = True
                return (0.0, 0.0, 0.0)
            return (0.0, 0.0, _clip(K_HEADING * err, MAX_OMEGA))

        # t: direction of travel (tangent just ahead); the body faces the tangent further ahead, but
        # never more than FACE_LIMIT away from t, so that it never has to drive backwards
        t = float(p.heading[self._index_at(p.s[self.k] + FEED_AHEAD)]) if len(p.s) > 1 else th
        ahead = float(p.heading[self._index_at(p.s[self.k] + HEADING_AHEAD)]) if len(p.s) > 1 else th
        face = t + _clip(wrap_angle(ahead - t), FACE_LIMIT)
        travel_err = wrap_angle(t - th)
        if abs(travel_err) > TURN_ENTER:
            self.turning = True
        elif abs(travel_err) < TURN_EXIT:
            self.turning = False
        if self.turning:
            return (0.0, 0.0, _clip(K_HEADING * travel_err, MAX_OMEGA))
        err = wrap_angle(face - th)
        omega = _clip(K_HEADING * err, MAX_OMEGA)

        # feed-forward along t, feedback towards the closest route point: tracks the route itself,
        # where a carrot would cut the inside of bends (and door frames)
        ex, ey = p.xy[self.k, 0] - x, p.xy[self.k, 1] - y
        v = min(MAX_VX,
                self._bend_speed(),                            # bends: slow down in time for them
                math.sqrt(2 * DECEL * to_end) + 0.05,          # the goal: arrive without overshoot
                MAX_VX * max(0.25, math.cos(travel_err)))      # misaligned: go gently
        wx, wy = v * math.cos(t) + K_TRACK * ex, v * math.sin(t) + K_TRACK * ey
        c, s = math.cos(th), math.sin(th)
        vx, vy = c * wx + s * wy, -s * wx + c * wy
        vx = max(vx, 0.0)
        scale = min(1.0, MAX_VX / vx if vx > MAX_VX else 1.0, MAX_VY / abs(vy) if abs(vy) > MAX_VY else 1.0)
        return (vx * scale, vy * scale, omega)

    def _bend_speed(self) -> float:
        """Fastest speed from which every bend in the next metre can be taken at 0.8 * MAX_OMEGA,
        braking at DECEL on the way."""
        p = self.path
        j = self._index_at(p.s[self.k] + 1.0) + 1
        bend = 0.8 * MAX_OMEGA / np.maximum(self._curv[self.k:j], 1e-6)
        return float(np.sqrt(bend ** 2 + 2 * DECEL * (p.s[self.k:j] - p.s[self.k])).min())


def _clip(v: float, limit: float) -> float:
    return max(-limit, min(limit, v))


@dataclass
class Rollout:
    """What the expert did: ``steps`` are (pose the command was issued at, command) pairs."""
    steps: list[tuple[Pose, Command]] = field(default_factory=list)
    final_pose: Pose = (0.0, 0.0, 0.0)
    reached: bool = False
    collisions: int = 0


def run_expert(plan: FloorPlan, start_pose: Pose, route: SmoothPath, *, goal_heading: float | None = None,
               dt: float = CONTROL_DT, max_steps: int | None = None) -> Rollout:
    """Drive ``route`` from ``start_pose`` with the expert, integrating through sim.kinematics.

    Stops when the goal (route end, and ``goal_heading`` if given) is reached or after ``max_steps``
    (default: enough for the route at a third of top speed plus a full turn, twice over).
    """
    expert = Expert(route, goal_heading)
    if max_steps is None:
        max_steps = int(2 * (route.length / (MAX_VX / 3) + 2 * math.pi / MAX_OMEGA) / dt) + 20
    out = Rollout(final_pose=tuple(float(v) for v in start_pose))
    pose = out.final_pose
    for _ in range(max_steps):
        cmd = expert.command(pose)
        if expert.done:
            out.reached = True
            break
        out.steps.append((pose, cmd))
        pose, hit = integrate(plan, pose, cmd, dt)
        out.collisions += int(hit)
    out.final_pose = pose
    return out
