"""How the explorer's io check (``agent.explore.Explorer._in_office``) separates offices from corridors
and halls: its look round on the spot (``_office_views``: pd on ``CHECK_HEADINGS`` headings) from poses
in offices (random, as missions start) and at door points and hall mouths (0.2 m jitter, random
heading), val buildings.  Prints how many of the views said office, per kind of pose.

    python benchmarks/office_check.py [--buildings 8]
"""
from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    import numpy as np
    import torch
    from agent.explore import CHECK_OFFICE_NEED, Explorer
    from agent.ground_truth import behavioral_graph
    from agent.perception import LandmarkMemory, PlaceDetector
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.locate import office_start_pose
    from sim.splits import building_seed
    from sim.world import World
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--buildings", type=int, default=8)
    args = ap.parse_args(argv)
    if args.buildings < 1:
        ap.error(f"--buildings must be >= 1, got {args.buildings}")
    torch.set_num_threads(1)
    pd, memory = PlaceDetector(), LandmarkMemory()
    rng = np.random.default_rng(0)
    counts: dict[str, list[int]] = {"office": [], "point": [], "hall": []}
    for i in range(args.buildings):
        plan = generate(building_seed("val", i), 8)
        graph = behavioral_graph(plan)
        poses = [("office", office_start_pose(plan, o.id, 7)) for o in plan.offices[:6]]
        poses += [(a["kind"], (a["x"] + rng.normal(0, .2), a["y"] + rng.normal(0, .2), rng.uniform(-math.pi, math.pi)))
                  for _, a in graph.nodes(data=True)
                  if a.get("kind") in ("point", "hall") and "x" in a and rng.random() < 0.5]
        with World(plan) as world:
            for kind, pose in poses:
                world.reset_robot(*pose)
                counts[kind].append(Explorer(SimBody(world), memory=memory, pd=pd)._office_views())
    for kind, c in counts.items():
        said = sum(n >= CHECK_OFFICE_NEED for n in c)
        print(f"{kind:7s} {len(c):3d} poses  views saying office: {dict(sorted(Counter(c).items()))}  "
              f"check says office: {said}/{len(c)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
