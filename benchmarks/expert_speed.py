"""Benchmark: expert demonstrations per behavior -- success rate and speed.

    python benchmarks/expert_speed.py [--episodes 50] [--offices 16] [--seed 0] [--behaviors ool cf ...]

For each behavior, ``--episodes`` episodes are drawn (seed ``--seed + k``) on floor plans with
``--offices`` offices (plan seeds 0, 1, ... that have an edge of that behavior, one episode per plan in
turn).  Each is planned (RRT*), smoothed (spline) and driven (expert, through sim.kinematics); its
commands are replayed open-loop from the start pose and the end scored with sim.episodes.success.
Prints per behavior: success rate, episodes that touched a wall, ms planning / smoothing / driving per
episode, and episodes per second (one core, plans generated before the clock starts).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agent.ground_truth import behavioral_graph  # noqa: E402
from agent.vocabulary import BEHAVIORS  # noqa: E402
from sim.episodes import edges_of, sample_episode, success  # noqa: E402
from sim.expert import run_expert  # noqa: E402
from sim.floorplan import generate  # noqa: E402
from sim.kinematics import integrate  # noqa: E402
from sim.planner import plan_route  # noqa: E402
from sim.robot import CONTROL_DT  # noqa: E402
from sim.spline import smooth  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=50, help="episodes per behavior")
    ap.add_argument("--offices", type=int, default=16, help="offices per floor plan")
    ap.add_argument("--seed", type=int, default=0, help="first episode seed")
    ap.add_argument("--plans", type=int, default=10, help="floor plans per behavior (at most)")
    ap.add_argument("--behaviors", nargs="*", default=list(BEHAVIORS), help="behaviors to run")
    args = ap.parse_args(argv)

    worlds = []
    plan_seed = 0
    while len(worlds) < args.plans or not all(any(edges_of(g, b) for _, g in worlds) for b in args.behaviors):
        plan = generate(plan_seed, args.offices)
        worlds.append((plan, behavioral_graph(plan)))
        plan_seed += 1
        if plan_seed > 200:
            break

    print(f"{'behavior':9} {'success':>8} {'walls':>6} {'plan ms':>8} {'spline ms':>9} {'drive ms':>8} {'ep/s':>6}")
    totals = [0, 0, 0.0]
    for b in args.behaviors:
        mine = [(p, g) for p, g in worlds if edges_of(g, b)][: args.plans]
        if not mine:
            print(f"{b:9} no plan of {args.offices} offices among seeds 0-{plan_seed - 1} has a {b!r} edge")
            continue
        wins = hits = 0
        t_plan = t_spline = t_drive = 0.0
        for k in range(args.episodes):
            plan, g = mine[k % len(mine)]
            ep = sample_episode(plan, b, args.seed + k, g)
            t0 = time.perf_counter()
            route = plan_route(plan, ep.start[:2], ep.goal[:2], seed=ep.seed)
            t1 = time.perf_counter()
            path = smooth(plan, route)
            t2 = time.perf_counter()
            run = run_expert(plan, ep.start, path, goal_heading=ep.goal[2])
            t3 = time.perf_counter()
            t_plan, t_spline, t_drive = t_plan + t1 - t0, t_spline + t2 - t1, t_drive + t3 - t2
            pose, touched = ep.start, False
            for _, cmd in run.steps:
                pose, hit = integrate(plan, pose, cmd, CONTROL_DT)
                touched |= hit
            wins += run.reached and success(b, plan, pose, ep.edge, g)
            hits += touched
        n = args.episodes
        total = t_plan + t_spline + t_drive
        totals[0] += wins
        totals[1] += n
        totals[2] += total
        print(f"{b:9} {wins / n:8.1%} {hits:6d} {1000 * t_plan / n:8.1f} {1000 * t_spline / n:9.1f} "
              f"{1000 * t_drive / n:8.1f} {n / total:6.1f}")
    if totals[1]:
        print(f"{'all':9} {totals[0] / totals[1]:8.1%} {'':6} {'':8} {'':9} {'':8} {totals[1] / totals[2]:6.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
