"""First-person rendering speed: frames/s at 160x120 (TinyRenderer, one process) in buildings of 16 and
64 offices.  The camera visits the behavioral graph's nodes (corridor, junction, hall and entrance
poses, the views behaviors actually see), cycling through them.

    python benchmarks/render_fps.py [--frames N] [--seed S] [--offices 16 64] [--gray]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agent.ground_truth import behavioral_graph  # noqa: E402
from sim.floorplan import generate  # noqa: E402
from sim.world import World  # noqa: E402


def measure(offices: int, frames: int, seed: int, gray: bool) -> float:
    plan = generate(seed, offices)
    g = behavioral_graph(plan)
    poses = [(d["x"], d["y"], d["heading"]) for _, d in g.nodes(data=True) if "heading" in d]
    with World(plan) as world:
        world.camera()                      # warm-up (texture upload)
        t0 = time.perf_counter()
        for i in range(frames):
            world.reset_robot(*poses[i % len(poses)])
            world.camera_gray() if gray else world.camera()
        return frames / (time.perf_counter() - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--offices", type=int, nargs="+", default=[16, 64])
    ap.add_argument("--gray", action="store_true")
    a = ap.parse_args()
    for n in a.offices:
        fps = measure(n, a.frames, a.seed, a.gray)
        print(f"offices={n:4d} seed={a.seed} frames={a.frames} {'gray' if a.gray else 'rgb'} 160x120: {fps:7.1f} frames/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
