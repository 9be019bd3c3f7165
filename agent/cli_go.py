"""``behavenav go``: plan one mission and execute it by vision, printing each activation as it happens.

    behavenav go --seed 3 O1 O9 --png route.png

Builds the building of ``--seed`` (as ``behavenav world`` does), gives it a guided tour that writes the
landmark memory, puts the robot anywhere in office FROM (``--pose-seed``), plans the route with the
fewest behavior activations, prints it in the paper's notation, runs it with the learned behaviors and
perception only, and prints where the robot believes it is and where it really is.
"""
from __future__ import annotations

import argparse
import sys
import time

from agent.errors import BehavenavError


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("go", help="plan a mission between two places and execute it by vision",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("start", metavar="FROM", help="office the robot starts in, e.g. O1")
    p.add_argument("goal", metavar="TO", help="place to go to, e.g. O9")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="building seed (default 0)")
    p.add_argument("--offices", type=int, default=16, metavar="K", help="offices in the building (default 16)")
    p.add_argument("--pose-seed", type=int, default=0, metavar="S", help="seed of the start pose in FROM (default 0)")
    p.add_argument("--png", default=None, metavar="PATH", help="write the map with the true trajectory here")
    p.add_argument("--weights", default=None, metavar="DIR", help="folder of behavior weight files (default: shipped)")
    p.add_argument("--no-replan", action="store_true", help="do not re-localise and re-plan when in trouble")
    p.set_defaults(func=run)
    return p


def format_event(e) -> str | None:
    """One progress line per activation end, re-localisation and re-plan (None for starts)."""
    if e.kind == "end":
        span = f"{e.triplets[0][0]} -> {e.triplets[-1][2]}"
        return f"  {e.behavior:<4} {span:<16} {e.steps:4d} steps  {'ok' if e.ok else 'FAILED'}  ({e.ended_by})"
    if e.kind == "relocalised":
        return f"  re-localised at {e.place}: {e.detail}"
    if e.kind == "replan":
        return f"  re-planned from {e.place}: {e.detail}"
    return None


def run(args: argparse.Namespace) -> int:
    import torch
    from agent.ground_truth import behavioral_graph
    from agent.missions import build_memory, run_mission
    from agent.planner import activations, check_place, format_plan, plan_route
    from sim.floorplan import generate
    from sim.locate import office_start_pose
    from sim.world import World
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    floor = generate(args.seed, offices=args.offices)
    graph = behavioral_graph(floor)
    check_place(graph, args.start, "start place FROM")
    check_place(graph, args.goal, "goal place TO")
    if graph.nodes[args.start].get("kind") != "office":
        raise BehavenavError(f"FROM must be an office (e.g. O1), got {args.start} ({graph.nodes[args.start].get('kind')})")
    plan = plan_route(graph, args.start, args.goal)
    print(f"building    seed {args.seed}: {len(floor.offices)} offices, graph {graph.number_of_nodes()} places")
    print(f"plan        {args.start} -> {args.goal}: {len(plan)} triplets, {activations(plan)} activations")
    for line in format_plan(plan).splitlines():
        print(f"              {line}")
    with World(floor) as world:
        memory = build_memory(world, graph, seed=args.seed)
        print(f"memory      {len(memory)} places from a guided tour ({memory.slots} views)")
        print("executing   learned behaviors, pd and lmpd only")
        sys.stdout.flush()

        def show(e) -> None:
            line = format_event(e)
            if line:
                print(line, flush=True)

        r = run_mission(world, graph, plan, start_place=args.start, memory=memory, on_event=show,
                        weights=args.weights, replan=not args.no_replan,
                        start_pose=office_start_pose(floor, args.start, args.pose_seed))
        if args.png:
            from sim.map_png import save_map_png
            save_map_png(floor, args.png, graph=graph, trajectory=r.trajectory,
                         title=f"seed {args.seed}: {args.start} -> {args.goal}: "
                               + ("reached" if r.success else f"FAILED ({r.failure})"))
            print(f"map         {args.png}")
    secs = time.perf_counter() - t0
    verdict = f"reached {args.goal}" if r.success else f"FAILED: {r.failure}"
    print(f"outcome     {verdict}; believed at {r.believed_place}, really at {r.true_place}; "
          f"{len(r.activations)} activations, {r.steps} steps, {r.replans} re-plans, {secs:.1f} s")
    return 0 if r.success else 1
