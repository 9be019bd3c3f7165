"""Leaving a hall when lost (``Explorer._leave_hall``): from random poses inside the halls of some val
buildings, how often the robot ends in a corridor, and in how many control steps.

    python benchmarks/leave_hall.py [--buildings 6] [--poses 10] [--offices 8] [--seed 0]

Each pose is uniform in the hall (0.4 m from its walls) with a uniform heading, as a failed ch leaves
the robot; "out" means the simulator puts the final pose in a corridor.  pd says hall at every pose
inside a hall (val 500000-500005, 12 poses x 12 headings each: 864 of 864), so it cannot show the way
out; the cf net does, turning round where it stalls.  Session 22, the defaults: out in a corridor
from 55 of 60 poses, median 140 control steps, max 382.  One core; about a minute.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    import torch
    from tqdm import tqdm
    from agent.explore import Explorer
    from sim.body import SimBody
    from sim.floorplan import HALL_HALF, generate
    from sim.splits import building_seed
    from sim.world import World
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--buildings", type=int, default=6)
    ap.add_argument("--poses", type=int, default=10, help="poses per hall")
    ap.add_argument("--offices", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0, help="seed of the poses")
    args = ap.parse_args(argv)
    if args.buildings < 1 or args.poses < 1 or args.offices < 1:
        ap.error("--buildings, --poses and --offices must be >= 1")
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    out, steps, trials = 0, [], 0
    bar = tqdm(range(args.buildings), desc="buildings", unit="building")
    for i in bar:
        plan = generate(building_seed("val", i), args.offices)
        if not plan.halls:
            continue
        world = World(plan)
        try:
            for hall in plan.halls:
                cx, cy = hall.rect.center
                for _ in range(args.poses):
                    x, y = (c + rng.uniform(-HALL_HALF + 0.4, HALL_HALF - 0.4) for c in (cx, cy))
                    world.reset_robot(x, y, rng.uniform(-math.pi, math.pi))
                    ex = Explorer(SimBody(world))
                    ex._leave_hall()
                    px, py, _ = world.pose()
                    trials += 1
                    if plan.place_type_at(px, py) == "corridor":
                        out += 1
                        steps.append(ex.steps)
        finally:
            world.close()
        bar.set_postfix(out=f"{out}/{trials}")
    if not trials:
        print("no hall in these buildings")
        return 1
    median = f"{np.median(steps):.0f}" if steps else "-"
    print(f"out in a corridor from {out} of {trials} hall poses; control steps to get out: median {median}, "
          f"max {max(steps) if steps else '-'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
