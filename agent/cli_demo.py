"""``behavenav demo``: the main job in one command.

Generates the default building, draws its map, gives the robot a direction in English, parses and
grounds it on the behavioral graph, drives it in PyBullet with the vision executor (learned behaviors,
place and landmark detectors: camera images only), and prints what happened.  ``--executor expert``
drives the same plan with the ground-truth expert instead, the yardstick.
"""
from __future__ import annotations

import argparse
import sys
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
    p.add_argument("--executor", choices=("auto", "vision", "expert"), default="auto",
                   help="vision (camera images only, default where installed) or expert (ground truth)")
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


def _default_direction(robot) -> str:
    """The farthest office in activations makes the most telling route; said as a person would."""
    from agent.planner import activations, plan_route
    from grammar.describe import describe
    b = robot.building
    far = max((o for o in b.offices_ids() if o != robot.start),
              key=lambda o: (activations(plan_route(b.graph, robot.start, o)), o))
    return describe(plan_route(b.graph, robot.start, far), b.graph)


def _write(text: str) -> None:
    sys.stdout.write(text)
    sys.stdout.flush()


def run(args: argparse.Namespace) -> int:
    from agent.api import Building, DirectionError, Robot
    from agent.planner import activations
    from agent.graph import format_triplet
    from agent.repl import LiveProgress

    from agent.api import one_thread
    one_thread()
    t0 = time.time()
    out = _out_dir(args.out)
    if args.offices < 1:
        raise BehavenavError(f"--offices must be a positive number of offices, got {args.offices}")
    building = Building.generate(args.seed, args.offices)
    print(f"building    {building.describe()}")
    with Robot(building, args.start, executor=args.executor, seed=args.seed) as robot:
        robot.save_map(out / "map.png", title=f"seed {args.seed}: the robot starts in {args.start}")
        print(f"map         {out / 'map.png'}")
        direction = args.direction or _default_direction(robot)
        print(f"robot       in {args.start}")
        print(f'direction   "{direction}"')
        try:
            found = robot.translate(direction)
        except DirectionError as exc:
            print(f"parse       could not follow it: {exc}")
            print("outcome     the robot did not move")
            return 1
        plan = [tuple(t) for t in found["plan"]]
        print(f"plan        {len(plan)} triplets, {activations(plan)} activations, goal {found['goal']}"
              + ("  (ambiguous: best reading chosen)" if found.get("ambiguous") else ""))
        for t in plan:
            print(f"              {format_triplet(t)}")
        how = {"vision": "the vision executor (camera images only: learned behaviors, pd, lmpd)",
               "expert": "the expert (ground truth: RRT* + spline + controller; not vision)"}[robot.executor]
        print(f"executing   with {how}")
        live = LiveProgress(_write)
        try:
            mission = robot.run(plan, direction=direction, on_event=live)
        finally:
            live.close()
        robot.save_map(out / "route.png", title=f"seed {args.seed}: {args.start} -> {mission.goal}: \"{direction}\"")
        robot.save_view(out / "view.png")
        print(f"route       {out / 'route.png'}   first-person view at the end: {out / 'view.png'}")
        r = mission.result
        print(f"outcome     {'SUCCESS' if mission.reached else 'FAILURE'}: {mission.why} (believed {r.believed_place or 'lost'}, "
              f"really at {r.true_place}, {r.steps} steps) in {time.time() - t0:.1f} s")
        return 0 if mission.reached else 1
