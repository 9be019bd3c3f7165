"""Which picture names a hall mouth: the most picture-like region (what exploration uses) against the
picture nearest straight ahead (``Explorer._far_picture``'s rule, ``FAR_PICTURE``), at every hall mouth
of some val buildings, checked against the simulator's segmentation.

    python benchmarks/hall_pictures.py [--buildings 8] [--offices 8]

The robot stands on each mouth's ground-truth pose and 0.5 m and 1 m behind it, facing into the hall.
A mouth's own picture hangs on the wall facing it; the side walls' pictures belong to other mouths.
Prints, for each rule, how often the picture it picks is the mouth's own, another's, or none.
Session 13, 8 val buildings (72 poses): most picture-like 54 own, 4 another's, 14 none; nearest
straight ahead 54 own, 0 another's, 18 none.  One core; about a minute.
"""
from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    import torch
    from agent.explore import FAR_COLUMNS, Explorer
    from agent.ground_truth import behavioral_graph
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.splits import building_seed
    from sim.world import World
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--buildings", type=int, default=8)
    ap.add_argument("--offices", type=int, default=8)
    args = ap.parse_args(argv)
    if args.buildings < 1 or args.offices < 1:
        ap.error("--buildings and --offices must be >= 1")
    torch.set_num_threads(1)
    counts = {"most picture-like": Counter(), "nearest straight ahead": Counter()}
    for i in range(args.buildings):
        plan = generate(building_seed("val", i), args.offices)
        truth = behavioral_graph(plan)
        world = World(plan)
        place_of = {b: lm.place for lid, b in world.landmark_bodies.items()
                    for lm in plan.landmarks if lm.id == lid}
        ex = Explorer(SimBody(world))
        try:
            for node, a in truth.nodes(data=True):
                if a.get("kind") != "hall":
                    continue
                for back in (0.0, 0.5, 1.0):
                    h = a["heading"]
                    world.reset_robot(a["x"] - back * math.cos(h), a["y"] - back * math.sin(h), h)
                    obs = ex.body.observe()
                    _, seg = world.render()
                    for rule, look in (("most picture-like", ex.eyes.look(obs)),
                                       ("nearest straight ahead", ex.eyes.central(obs, FAR_COLUMNS))):
                        if look.region is None:
                            counts[rule]["none"] += 1
                            continue
                        c = look.centre % ex.eyes.cols          # the picture's columns, all rows
                        shown = Counter(place_of.get(b) for b in
                                        np.asarray(seg)[:, max(0, c - 1) * 16:(c + 2) * 16].ravel())
                        shown.pop(None, None)
                        got = shown.most_common(1)[0][0] if shown else None
                        counts[rule]["own" if got == node else "another's" if got else "none"] += 1
        finally:
            world.close()
    for rule, c in counts.items():
        other = c["another's"]
        print(f"{rule:24s} own {c['own']}, another's {other}, none {c['none']} "
              f"(of {sum(c.values())} mouth poses)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
