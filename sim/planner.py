"""Expert routes: OMPL RRT* over the robot's 2-D position space among thickened walls (paper §III-A).

The paper plans in a C-space whose walls are thickened so that routes keep to the middle of corridors.
A hard thickening by ROBOT_RADIUS + 0.25 m would close our 1 m doors, so the thickening is split in
two: a hard part (``min_margin``, a few cm beyond the robot's radius: states closer than that are
invalid) and a soft part (``margin``: clearance below ROBOT_RADIUS + margin costs extra, quadratically),
which RRT* minimises together with path length.  Doors stay open and corridors are still followed down
their middle.

Clearance comes from an exact distance raster (:func:`sim.kinematics.clearance` at cell centres) of a
window around start and goal only, so planning cost does not grow with the building.  Heading is not
planned: it follows the spline tangent (sim/spline.py).  RRT* stops after a fixed number of
iterations, which makes routes a function of the seed; the time limit is only a safety net.  RRT* is
followed by cost-aware shortcutting, which removes the zig-zags an early-stopped RRT* leaves.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from agent.errors import BehavenavError
from sim.floorplan import FloorPlan
from sim.kinematics import clearance, wall_boxes
from sim.robot import ROBOT_RADIUS

Point = tuple[float, float]


class PlanningError(BehavenavError):
    """No route: start or goal too close to a wall, goal unreachable, or no route within the budget."""


@dataclass(frozen=True)
class ClearanceMap:
    """Exact wall clearance (m) at the centres of a ``res``-metre raster whose corner is (x0, y0)."""
    x0: float
    y0: float
    res: float
    values: np.ndarray   # (nx, ny)

    def cell(self, x: float, y: float) -> tuple[int, int] | None:
        i, j = math.floor((x - self.x0) / self.res), math.floor((y - self.y0) / self.res)
        if 0 <= i < self.values.shape[0] and 0 <= j < self.values.shape[1]:
            return i, j
        return None

    def at(self, x: float, y: float) -> float:
        """Clearance of the cell containing (x, y); 0 outside the raster."""
        c = self.cell(x, y)
        return 0.0 if c is None else float(self.values[c])


def clearance_map(plan: FloorPlan, lo: Point, hi: Point, res: float = 0.04, cap: float = 1.0) -> ClearanceMap:
    """Raster of exact clearance (capped at ``cap``) over the box ``lo``-``hi``, clipped to the plan.

    Each wall only updates the cells within ``cap`` of it, so the cost is proportional to wall length.
    """
    b = plan.bounds
    x0, y0 = max(lo[0], b.x0), max(lo[1], b.y0)
    x1, y1 = min(hi[0], b.x1), min(hi[1], b.y1)
    nx, ny = max(1, math.ceil((x1 - x0) / res)), max(1, math.ceil((y1 - y0) / res))
    vals = np.full((nx, ny), float(cap))
    boxes = wall_boxes(plan)
    near = ((boxes[:, 2] >= x0 - cap) & (boxes[:, 0] <= x1 + cap)
            & (boxes[:, 3] >= y0 - cap) & (boxes[:, 1] <= y1 + cap))
    for bx0, by0, bx1, by1 in boxes[near]:
        i0, i1 = max(0, int((bx0 - cap - x0) / res)), min(nx, math.ceil((bx1 + cap - x0) / res))
        j0, j1 = max(0, int((by0 - cap - y0) / res)), min(ny, math.ceil((by1 + cap - y0) / res))
        if i0 >= i1 or j0 >= j1:
            continue
        cx = x0 + (np.arange(i0, i1) + 0.5) * res
        cy = y0 + (np.arange(j0, j1) + 0.5) * res
        dx = np.maximum(np.maximum(bx0 - cx, 0.0), cx - bx1)
        dy = np.maximum(np.maximum(by0 - cy, 0.0), cy - by1)
        d = np.hypot(dx[:, None], dy[None, :])
        np.minimum(vals[i0:i1, j0:j1], d, out=vals[i0:i1, j0:j1])
    return ClearanceMap(x0, y0, res, vals)


def plan_route(plan: FloorPlan, start: Point, goal: Point, *, seed: int = 0, margin: float = 0.5,
               min_margin: float = 0.1, weight: float = 4.0, iterations: int = 500,
               time_limit: float = 2.0, pad: float = 3.0, res: float = 0.04,
               step: float = 0.5, shortcuts: int = 200) -> list[Point]:
    """RRT* route from ``start`` to ``goal`` (world x, y) as a list of waypoints, start and goal included.

    ``margin``/``min_margin``: soft/hard clearance beyond ROBOT_RADIUS (see module docstring);
    ``weight``: how much a metre at zero soft clearance costs beyond its length; ``iterations``: RRT*
    iterations after which it stops once it has a route (with none after four times as many,
    RRT-Connect takes over; both deterministic given ``seed``); ``time_limit``: seconds after which it
    gives up (a route found only then is returned with a warning, as it is not reproducible);
    ``pad``: metres of plan around the start-goal box that the planner may use (widened automatically
    when that box does not connect them); ``step``: RRT* range (longest edge, m); ``shortcuts``:
    attempts at straightening the RRT* route where that lowers its cost (see :func:`_shortcut`).
    Raises PlanningError when start or goal is too close to a wall or no route exists.
    """
    from ompl import base as ob, geometric as og, util as ou

    hard = ROBOT_RADIUS + min_margin
    (sx, sy), (gx, gy) = (float(start[0]), float(start[1])), (float(goal[0]), float(goal[1]))
    for name, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
        c = float(clearance(plan, np.array([[x, y]]))[0])
        if c < hard:
            raise PlanningError(f"{name} ({x:.2f}, {y:.2f}) is {c:.2f} m from a wall; the robot needs {hard:.2f} m")
    cmap, free = _connected_window(plan, (sx, sy), (gx, gy), pad, res, hard)

    vals = cmap.values
    soft = ROBOT_RADIUS + margin
    cost = 1.0 + weight * (np.clip(soft - vals, 0.0, None) / max(margin, 1e-6)) ** 2
    cost_grid = cost.tolist()          # nested lists: the fastest per-state lookup from Python
    valid_grid = free.tolist()
    x0, y0, nx, ny = cmap.x0, cmap.y0, vals.shape[0], vals.shape[1]

    def valid(s) -> bool:
        i, j = int((s[0] - x0) / res), int((s[1] - y0) / res)
        return 0 <= i < nx and 0 <= j < ny and valid_grid[i][j]

    def cost_at(x: float, y: float) -> float:
        i, j = min(max(int((x - x0) / res), 0), nx - 1), min(max(int((y - y0) / res), 0), ny - 1)
        return cost_grid[i][j]

    class ClearanceCost(ob.OptimizationObjective):
        """Length weighted by the soft-clearance penalty at the ends and middle of each edge."""

        def motionCost(self, a, b):  # noqa: N802 (OMPL's name)
            ax, ay, bx, by = a[0], a[1], b[0], b[1]
            mid = cost_at((ax + bx) / 2, (ay + by) / 2)
            return ob.Cost(math.hypot(bx - ax, by - ay) * 0.25 * (cost_at(ax, ay) + 2 * mid + cost_at(bx, by)))

        def stateCost(self, s):  # noqa: N802
            return ob.Cost(cost_at(s[0], s[1]))

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)   # setSeed complains once RNGs exist, yet reseeds all later ones
    try:
        ou.RNG.setSeed(1 + seed % 2_147_483_646)
        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, x0)
        bounds.setHigh(0, x0 + nx * res)
        bounds.setLow(1, y0)
        bounds.setHigh(1, y0 + ny * res)
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(valid)
        si.setStateValidityCheckingResolution(res / 2 / space.getMaximumExtent())
        si.setup()
        pdef = ob.ProblemDefinition(si)
        s0, s1 = si.allocState(), si.allocState()
        s0[0], s0[1], s1[0], s1[1] = sx, sy, gx, gy
        pdef.setStartAndGoalStates(s0, s1, res)
        objective = ClearanceCost(si)
        pdef.setOptimizationObjective(objective)
        planner = og.RRTstar(si)
        planner.setRange(step)
        planner.setProblemDefinition(pdef)
        planner.setup()
        deadline = time.monotonic() + time_limit
        timed_out = [False]

        def out_of_time() -> bool:
            timed_out[0] = timed_out[0] or time.monotonic() > deadline
            return timed_out[0]

        def done() -> bool:
            n = planner.numIterations()
            return out_of_time() or n >= 4 * iterations or (
                n >= iterations and math.isfinite(planner.bestCost().value()))

        planner.solve(ob.PlannerTerminationCondition(done))
        if not pdef.hasExactSolution() and not timed_out[0]:
            # RRT* samples a whole window uniformly and is slow to thread a 0.9 m door (twice, for
            # oio); bidirectional RRT-Connect finds one quickly, and the shortcuts below improve it
            pdef.clearSolutionPaths()
            planner = og.RRTConnect(si)
            planner.setRange(step)
            planner.setProblemDefinition(pdef)
            planner.setup()
            planner.solve(ob.PlannerTerminationCondition(out_of_time))
        if not pdef.hasExactSolution():
            raise PlanningError(f"no route from ({sx:.2f}, {sy:.2f}) to ({gx:.2f}, {gy:.2f}) "
                                f"within {time_limit:.1f} s (RRT*, then RRT-Connect)")
        if timed_out[0]:
            warnings.warn(f"the planner hit its {time_limit:.1f} s limit; this route is not reproducible "
                          "from the seed", RuntimeWarning, stacklevel=2)
        path = pdef.getSolutionPath()
        route = [(path.getState(k)[0], path.getState(k)[1]) for k in range(path.getStateCount())]
    finally:
        ou.setLogLevel(level)
    route[0], route[-1] = (sx, sy), (gx, gy)
    return _shortcut(np.array(route), cmap, free, cost, np.random.default_rng(seed), shortcuts)


def _shortcut(route: np.ndarray, cmap: ClearanceMap, free: np.ndarray, cost: np.ndarray,
              rng: np.random.Generator, attempts: int) -> list[Point]:
    """Replace sub-paths of ``route`` (between vertices, or between points inside edges) by straight
    segments that are valid and cheaper.

    RRT* stopped early leaves zig-zags; a cost-aware shortcut straightens them without pulling the
    route out of the middle of a corridor (that would cost more) -- plain length shortcuts would.
    """
    res = cmap.res
    nx, ny = cost.shape

    def samples(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        n = max(2, math.ceil(float(np.linalg.norm(b - a)) / (res / 2)) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        p = a + (b - a) * t
        i = np.clip(((p[:, 0] - cmap.x0) / res).astype(int), 0, nx - 1)
        j = np.clip(((p[:, 1] - cmap.y0) / res).astype(int), 0, ny - 1)
        return i, j, float(np.linalg.norm(b - a)) / (n - 1)

    def seg_cost(a: np.ndarray, b: np.ndarray) -> float:
        i, j, ds = samples(a, b)
        c = cost[i, j]
        return float((c.sum() - 0.5 * (c[0] + c[-1])) * ds)

    pts = list(route)
    edge = [seg_cost(a, b) for a, b in zip(pts[:-1], pts[1:])]
    for attempt in range(attempts):
        if len(pts) < 3:
            break
        if attempt % 2 == 0:       # vertex to vertex: drops whole detours
            a, b = sorted(rng.choice(len(pts), size=2, replace=False))
            if b - a < 2:
                continue
            i, j, _ = samples(pts[a], pts[b])
            if not free[i, j].all():
                continue
            c = seg_cost(pts[a], pts[b])
            if c < sum(edge[a:b]) - 1e-9:
                pts[a + 1:b] = []
                edge[a:b] = [c]
            continue
        # between points inside two edges: cuts spikes and corners that vertices alone cannot
        cum = np.concatenate([[0.0], np.cumsum([np.linalg.norm(q - p) for p, q in zip(pts[:-1], pts[1:])])])
        sa, sb = np.sort(rng.uniform(0.0, cum[-1], 2))
        a = min(int(np.searchsorted(cum, sa, side="right")) - 1, len(pts) - 2)
        b = min(int(np.searchsorted(cum, sb, side="right")) - 1, len(pts) - 2)
        if a == b:
            continue
        pa = pts[a] + (pts[a + 1] - pts[a]) * ((sa - cum[a]) / max(cum[a + 1] - cum[a], 1e-12))
        pb = pts[b] + (pts[b + 1] - pts[b]) * ((sb - cum[b]) / max(cum[b + 1] - cum[b], 1e-12))
        i, j, _ = samples(pa, pb)
        if not free[i, j].all():
            continue
        head, mid, tail = seg_cost(pts[a], pa), seg_cost(pa, pb), seg_cost(pb, pts[b + 1])
        old = seg_cost(pa, pts[a + 1]) + sum(edge[a + 1:b]) + seg_cost(pts[b], pb)
        if mid < old - 1e-9:
            pts[a + 1:b + 1] = [pa, pb]
            edge[a:b + 1] = [head, mid, tail]
    return [(float(x), float(y)) for x, y in pts]


def _connected_window(plan: FloorPlan, start: Point, goal: Point, pad: float, res: float,
                      hard: float) -> tuple[ClearanceMap, np.ndarray]:
    """The smallest of a few growing windows in which start and goal share a free component, and its
    free-cell mask (the cells of start and goal count as free: their exact clearance was checked).

    Checking connectivity on the raster first turns an unreachable goal into an immediate, clear error
    instead of a planner running out of time.
    """
    b = plan.bounds
    whole = max(b.x1 - b.x0, b.y1 - b.y0)
    for p in (pad, 3 * pad, whole):
        lo = (min(start[0], goal[0]) - p, min(start[1], goal[1]) - p)
        hi = (max(start[0], goal[0]) + p, max(start[1], goal[1]) + p)
        cmap = clearance_map(plan, lo, hi, res)
        a, g = cmap.cell(*start), cmap.cell(*goal)
        if a is None or g is None:
            continue
        free = cmap.values >= hard
        free[a] = free[g] = True
        labels, _ = ndimage.label(free)
        if labels[a] == labels[g]:
            return cmap, free
    raise PlanningError(f"goal ({goal[0]:.2f}, {goal[1]:.2f}) cannot be reached from "
                        f"({start[0]:.2f}, {start[1]:.2f}): no free passage of width {2 * hard:.2f} m joins them")
