"""Dataset generation speed: frames recorded per second per worker, the scaling from 1 to K workers,
bytes per frame on disk, and what a dataset of ``--target`` frames per behavior would take.

    python benchmarks/datagen_speed.py [--behaviors all] [--episodes 3] [--offices 16] [--workers 1 2]
                                       [--target 30000] [--seed 0]

Each worker count generates the same dataset from scratch into a temporary folder (wall time includes
starting the worker processes).  CPU seconds (this process and its workers) are printed too: on a
shared machine wall-clock rates drop with other people's load (the load average is printed), CPU time
per frame much less.  Per-behavior figures come from the 1-worker run (one shard per behavior, timed
in this process).
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agent.vocabulary import BEHAVIORS  # noqa: E402
from sim.datagen import DatagenConfig, generate_dataset  # noqa: E402


def _cpu() -> float:
    """CPU seconds of this process and its finished children (pool workers, once joined)."""
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def run(cfg: DatagenConfig, workers: int) -> tuple[dict, float, float, dict[str, float]]:
    """Manifest, wall seconds, CPU seconds and (for 1 worker) CPU seconds per behavior."""
    marks: list[tuple[str, float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), _cpu()
        m = generate_dataset(cfg, tmp, workers=workers, progress=False,
                             on_shard=lambda meta: marks.append((meta["behavior"], _cpu())))
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
    per, last = {}, c0
    for b, t in marks:
        per[b] = per.get(b, 0.0) + t - last
        last = t
    return m, wall, cpu, per


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--behaviors", default="all")
    ap.add_argument("--episodes", type=int, default=3, help="episodes per behavior")
    ap.add_argument("--offices", type=int, default=16)
    ap.add_argument("--maps", type=int, default=50)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--target", type=int, default=30000, help="frames per behavior to extrapolate to")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    behaviors = BEHAVIORS if a.behaviors == "all" else tuple(a.behaviors.split(","))
    cfg = DatagenConfig(behaviors=behaviors, episodes=a.episodes, seed=a.seed, maps=a.maps, offices=a.offices,
                        shard_episodes=a.episodes).check()
    print(f"datagen speed: {len(behaviors)} behaviors x {a.episodes} episodes, {a.offices}-office buildings, "
          f"seed {a.seed}, defaults (jitter 5 deg, recovery 0.2/step, rgb)")
    base = None
    per_b: dict[str, float] = {}
    m1 = None
    for k in sorted(set(a.workers)):
        load = os.getloadavg()[0]
        m, wall, cpu, per = run(cfg, k)
        fps = m["frames"] / wall
        if k == 1:
            base, per_b, m1 = fps, per, m
        scale = f"  scaling x{fps / base:.2f} vs 1 worker" if base and k > 1 else ""
        print(f"workers={k}: {m['frames']} frames in {wall:.1f} s = {fps:.1f} frames/s, "
              f"{fps / k:.1f} frames/s per worker{scale}; {m['frames'] / cpu:.1f} frames per CPU-second "
              f"(load average {load:.1f} on {os.cpu_count()} cores before the run)")
    if m1 is None:
        return 0
    print(f"\ndisk: {m1['bytes'] / m1['frames'] / 1e3:.1f} kB/frame "
          f"({m1['rgb_frames'] / m1['frames']:.0%} of frames also in RGB)")
    print(f"\n{'behavior':<9}{'frames/ep':>10}{'frames/cpu-s':>13}{'cpu-h for target':>17}   (target {a.target} frames)")
    total = 0.0
    for b in behaviors:
        fr, eps = m1["behaviors"][b], m1["behavior_episodes"][b]
        if not fr:
            print(f"{b:<9}{'-':>10}")
            continue
        rate = fr / per_b[b]
        hours = a.target / rate / 3600
        total += hours
        print(f"{b:<9}{fr / max(eps, 1):>10.0f}{rate:>13.1f}{hours:>17.2f}")
    print(f"all: {total:.1f} CPU-hours (wall: divide by the workers' scaling above); "
          f"{a.target * len(behaviors) * m1['bytes'] / m1['frames'] / 1e9:.1f} GB on disk")
    return 0


if __name__ == "__main__":
    sys.exit(main())
