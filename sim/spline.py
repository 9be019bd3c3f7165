"""Smooth an RRT* route with a cubic spline, the way a person would walk it (paper §III-A).

RRT* waypoints zig-zag; a smoothing cubic B-spline over arc length (scipy ``splprep``) irons that out
and gives headings as tangents.  Smoothing may cut a corner into a door frame, so the dense result is
checked against the exact wall geometry and smoothing is reduced step by step (down to an interpolating
spline, then the plain polyline) until it clears.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import splev, splprep

from agent.errors import BehavenavError
from sim.floorplan import FloorPlan
from sim.kinematics import clearance
from sim.robot import ROBOT_RADIUS

SPACING = 0.05          # m between samples of the smoothed path
KNOT_SPACING = 0.2      # m between the resampled route points that the spline is fitted to


@dataclass(frozen=True)
class SmoothPath:
    """Dense samples of a smoothed route: positions (n, 2), tangent headings (n,), arc length (n,)."""
    xy: np.ndarray
    heading: np.ndarray
    s: np.ndarray

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def min_clearance(self, plan: FloorPlan) -> float:
        return float(clearance(plan, self.xy).min())


def _resample(pts: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline ``pts`` at (nearly) uniform arc-length spacing, its corners kept."""
    out = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(1, math.ceil(np.linalg.norm(b - a) / spacing))
        out.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.array(out)


def _arc(xy: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])


def _polyline(pts: np.ndarray) -> SmoothPath:
    xy = _resample(pts, SPACING)
    d = np.diff(xy, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    return SmoothPath(xy, np.append(h, h[-1]), _arc(xy))


def smooth(plan: FloorPlan, route: list[tuple[float, float]], *, smoothing: float = 0.15,
           min_clearance: float = ROBOT_RADIUS + 0.1) -> SmoothPath:
    """Cubic-spline version of ``route`` whose every sample keeps ``min_clearance`` from the walls.

    ``smoothing`` is the RMS distance (m) the spline may stray from the resampled route; it is halved
    until the path clears, then 0 (interpolation), then the route itself is used.  If even the route is
    closer than ROBOT_RADIUS to a wall, BehavenavError.
    """
    pts = np.asarray(route, dtype=float).reshape(-1, 2)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
    pts = pts[keep]
    if len(pts) < 2:
        return SmoothPath(pts.copy(), np.zeros(len(pts)), np.zeros(len(pts)))
    knots = _resample(pts, KNOT_SPACING)
    u = _arc(knots)
    length = u[-1]
    u = u / length
    m = len(knots)
    w = np.ones(m)
    w[[0, -1]] = 100.0     # pin the ends: start pose and goal are not negotiable
    n = max(2, math.ceil(length / SPACING) + 1)
    uu = np.linspace(0.0, 1.0, n)
    k = min(3, m - 1)
    for sigma in (smoothing, smoothing / 2, smoothing / 4, 0.0):
        tck, _ = splprep([knots[:, 0], knots[:, 1]], u=u, w=w, k=k, s=m * sigma ** 2)
        x, y = splev(uu, tck)
        dx, dy = splev(uu, tck, der=1)
        xy = np.stack([x, y], axis=1)
        xy[0], xy[-1] = pts[0], pts[-1]
        if clearance(plan, xy).min() >= min_clearance:
            return SmoothPath(xy, np.arctan2(dy, dx), _arc(xy))
    path = _polyline(pts)
    c = path.min_clearance(plan)
    if c < ROBOT_RADIUS:
        raise BehavenavError(f"route comes {c:.3f} m from a wall, less than the robot's radius {ROBOT_RADIUS}")
    return path
