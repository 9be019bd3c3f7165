"""Why missions on a learned graph fail: the graph or the memory?  Explore one building, then run the
same missions four ways: on the learned graph with the memory exploration wrote, on the learned graph
with the guided tour's memory renamed to the explorer's picture names (each ``L<n>`` gets the tour's
keys of the place the scorer matched it to), and on the ground truth with the tour's memory, with and
without the tour's word on which side of its door each picture hangs (``picture_sides``, which a
learned graph lacks).

    python benchmarks/explore_memory_split.py --seed 1000003 [--missions 10] [--offices 8]

Start and goal offices and start poses are drawn as in ``benchmarks/explore_buildings.py --missions``
(the first K of its missions).  Session 19, 1000003 (precision 100%, recall 96%): 8, 8 and 10 of 10,
so there the memory is not what fails; session 20 (the same scores): 8 and 8 on the learned graph,
10 and 10 on the ground truth with and without picture sides, so they are not what fails either.
Session 21 (the executor's recovery after driving past a door now works on learned graphs too):
10, 10, 10 and 10 of 10.
One core; minutes.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def renamed_memory(tour, table: dict[str, str]):
    """The tour's memory with each explorer picture name carrying the keys of its matched place."""
    from agent.perception import LandmarkMemory
    mem = LandmarkMemory(tour.detector)
    for name, place in table.items():
        if place in tour.places:
            mem.add_keys(name, tour.keys_of(place))
    return mem


def main(argv=None) -> int:
    import torch
    from agent.cli_explore import explore_building
    from explore_buildings import learned_offices
    from agent.errors import BehavenavError
    from agent.missions import build_memory, run_mission
    from sim.locate import office_start_pose, true_place
    from sim.world import World
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, required=True, help="building seed (eval 1000000+, val 500000+)")
    ap.add_argument("--missions", type=int, default=10)
    ap.add_argument("--offices", type=int, default=8)
    args = ap.parse_args(argv)
    if args.missions < 1 or args.offices < 2:
        ap.error(f"--missions must be >= 1 and --offices >= 2, got {args.missions} and {args.offices}")
    torch.set_num_threads(1)
    s = explore_building(args.seed, args.offices)
    o = s["_objects"]
    plan, truth, learned, memory = o["plan"], o["truth"], o["graph"], o["memory"]
    print(f"seed {args.seed}: precision {s['precision']}, recall {s['recall']}")
    inverse = learned_offices(s)
    rng = np.random.default_rng([args.seed, 0xE7])
    offices = [x.id for x in plan.offices]
    out = {"truth": 0, "truth, no picture sides": 0, "learned, explored memory": 0,
           "learned, tour memory renamed": 0, "unplannable": 0}
    world = World(plan)
    try:
        tour = build_memory(world, truth)
        renamed = renamed_memory(tour, s["landmark_places"])
        for m in range(args.missions):
            a, b = (str(x) for x in rng.choice(offices, size=2, replace=False))
            pose = office_start_pose(plan, a, args.seed * 1000 + m)
            out["truth"] += int(run_mission(world, truth, b, start_place=a, memory=tour, start_pose=pose).success)
            out["truth, no picture sides"] += int(run_mission(world, truth, b, start_place=a, memory=tour,
                                                              start_pose=pose, picture_sides={}).success)
            if a not in inverse or b not in inverse:
                out["unplannable"] += 1
                continue
            for key, mem in (("learned, explored memory", memory), ("learned, tour memory renamed", renamed)):
                try:
                    run_mission(world, learned, inverse[b], start_place=inverse[a], memory=mem, start_pose=pose)
                    out[key] += int(true_place(plan, truth, world.pose()) == b)
                except BehavenavError:
                    pass
            print(f"mission {m} {a} -> {b}: {out}", flush=True)
    finally:
        world.close()
    print(", ".join(f"{k} {v}/{args.missions}" for k, v in out.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
