"""``behavenav demo``: the main job in one command.

Generates the default building, draws its map, gives the robot a direction in English, parses and
grounds it on the behavioral graph, runs it in PyBullet, and prints what happened.

Until the learned behaviors are trained and shipped, the plan is driven by the expert (ground truth:
RRT* + spline + controller), and the output says so.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from agent.errors import BehavenavError


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("demo", help="generate a building, give the robot a direction in English, run it",
                              description=__doc__.split("\n\n")[1])
    p.add_argument("--seed", type=int, default=0, metavar="N", help="building seed (default 0)")
    p.add_argument("--offices", type=int, default=16, metavar="K", help="offices in the building (default 16)")
    p.add_argument("--start", default="O1", metavar="OFFICE", help="where the robot stands (default O1)")
    p.add_argument("--direction", default=None, metavar="TEXT",
                   help="the direction to follow (default: a description of the route to the farthest office)")
    p.add_argument("--out", default="behavenav-demo", metavar="DIR", help="where to write the PNGs (default ./behavenav-demo)")
    p.set_defaults(func=run)
    return p


def _out_dir(path: str) -> Path:
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise BehavenavError(f"cannot write to output directory {out}: {exc.strerror or exc}") from None
    return out


def run(args: argparse.Namespace) -> int:
    from agent.ground_truth import behavioral_graph
    from agent.graph import format_triplet
    from agent.planner import activations, check_place, plan_route
    from grammar.describe import describe
    from grammar.translate import translate
    from sim.floorplan import generate
    from sim.map_png import save_map_png
    from sim.oracle import run_plan

    t0 = time.time()
    out = _out_dir(args.out)
    floor = generate(args.seed, offices=args.offices)
    graph = behavioral_graph(floor)
    check_place(graph, args.start, "start office")
    if graph.nodes[args.start].get("kind") != "office":
        raise BehavenavError(f"--start must be an office (e.g. O1), got {args.start} ({graph.nodes[args.start].get('kind')})")
    w, h = floor.size
    print(f"building    seed {args.seed}: {len(floor.offices)} offices, {len(floor.corridors)} corridors, "
          f"{len(floor.junctions)} junctions, {len(floor.halls)} hall{'s' if len(floor.halls) != 1 else ''}, {w:.0f} m x {h:.0f} m")
    save_map_png(floor, out / "map.png", graph=graph)
    print(f"map         {out / 'map.png'}")

    direction = args.direction
    if direction is None:   # the farthest office, in activations, makes the most telling route
        far = max((o.id for o in floor.offices if o.id != args.start),
                  key=lambda o: (activations(plan_route(graph, args.start, o)), o))
        direction = describe(plan_route(graph, args.start, far), graph)
    print(f"robot       in {args.start}")
    print(f'direction   "{direction}"')
    result = translate(direction, graph, args.start)
    if result["error"]:
        print(f"parse       could not follow it: {result['error']}")
        print("outcome     the robot did not move")
        return 1
    plan = [tuple(t) for t in result["plan"]]
    print(f"plan        {len(plan)} triplets, {activations(plan)} activations, goal {result['goal']}"
          + ("  (ambiguous: best reading chosen)" if result.get("ambiguous") else ""))
    for t in plan:
        print(f"              {format_triplet(t)}")

    office = floor.office(args.start)
    x, y = office.rect.center
    start = (x, y, 0.0)
    print("executing   with the expert (ground-truth behaviors; learned behaviors are not shipped yet)")

    def progress(act, event: str) -> None:
        if event == "end":
            span = f"{act.triplets[0][0]} -> {act.triplets[-1][2]}"
            print(f"  {act.behavior:<4} {span:<22} {act.steps:4d} steps  {'ok' if act.success else 'FAILED'}")

    run_ = run_plan(floor, graph, plan, start, seed=args.seed, on_activation=progress)
    where = floor.place_type_at(*run_.final_pose[:2])
    goal_office = result["goal"]
    inside = goal_office in {o.id for o in floor.offices} and \
        floor.region_at(*run_.final_pose[:2]) == 2 + [o.id for o in floor.offices].index(goal_office)
    save_map_png(floor, out / "route.png", trajectory=run_.trajectory,
                 title=f"seed {args.seed}: {args.start} -> {goal_office}: \"{direction}\"")
    _save_view(floor, run_.final_pose, out / "view.png")
    print(f"route       {out / 'route.png'}   first-person view at the end: {out / 'view.png'}")
    ok = run_.success and (inside or goal_office not in {o.id for o in floor.offices})
    print(f"outcome     {'reached ' + str(goal_office) if ok else 'FAILED'} (robot is in a{'n' if where == 'office' else ''} "
          f"{where}, {sum(a.steps for a in run_.activations)} steps) in {time.time() - t0:.1f} s")
    return 0 if ok else 1


def _save_view(floor, pose, path: Path) -> None:
    from sim.world import World, save_view_png
    with World(floor) as world:
        world.reset_robot(*pose)
        save_view_png(world, path, scale=3)
