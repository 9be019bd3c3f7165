"""Per-frame inference time on ONE CPU core of the navigational behaviors (and of pd / lmpd when
agent/perception.py and their weights exist), plus each model's training time from its weight file.

    python benchmarks/inference_speed.py [--weights DIR] [--frames 300] [--repeats 5]

A behavior's time is a whole ``Behavior.act`` call (pooling, frame memory, net, clipping) on 160x120
gray camera-sized images; the figure is the best of ``--repeats`` means over ``--frames`` calls (the
least disturbed by other processes on a shared machine), with the median of those means beside it.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from agent.errors import BehavenavError  # noqa: E402
from agent.train_behaviors import MODELS  # noqa: E402
from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH  # noqa: E402

BEHAVIOR_OF = {"cf": "cf", "io": "ior", "oo": "oor", "ch": "chl", "cc": "ccr", "oio": "oio"}


def timed(fn, inputs, repeats: int) -> tuple[float, float]:
    """(best, median) over ``repeats`` of the mean ms per call of ``fn`` over ``inputs``."""
    for x in inputs[:20]:
        fn(x)
    means = []
    for _ in range(repeats):
        t = time.perf_counter()
        for x in inputs:
            fn(x)
        means.append((time.perf_counter() - t) / len(inputs) * 1000)
    return min(means), statistics.median(means)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", default=None, help="folder of <family>.pt (default: shipped weights)")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    gray = [rng.integers(0, 256, (IMAGE_HEIGHT, IMAGE_WIDTH), dtype=np.uint8) for _ in range(a.frames)]
    rgb = [rng.integers(0, 256, (IMAGE_HEIGHT, IMAGE_WIDTH, 3), dtype=np.uint8) for _ in range(a.frames)]
    rows, total = [], 0.0
    from agent.behaviors import load_behavior
    for fam in MODELS:
        try:
            b = load_behavior(BEHAVIOR_OF[fam], a.weights)
        except BehavenavError as exc:
            rows.append((fam, None, None, None, str(exc)))
            continue
        b.reset()
        best, med = timed(b.act, gray, a.repeats)
        meta = b.meta
        rows.append((fam, best, med, meta.get("train_seconds"),
                     f"frames {b.net.frames}x stride {b.net.stride}, {sum(p.numel() for p in b.net.parameters())} params"))
    nav = [r[1] for r in rows if r[1] is not None]
    # one navigational behavior runs at a time: the per-frame cost is the slowest one's
    try:
        import agent.perception as perception
    except ImportError:
        perception = None
    perc = 0.0
    if perception is not None:
        for name, make, call, imgs in (
                ("pd", lambda: perception.PlaceDetector(), lambda m: m.predict, rgb),
                ("lmpd", lambda: perception.LandmarkDetector(), lambda m: m.queries, rgb)):
            try:
                m = make()
            except Exception as exc:        # missing weights, other API: report, do not fail
                rows.append((name, None, None, None, f"{type(exc).__name__}: {exc}"))
                continue
            best, med = timed(call(m), imgs, a.repeats)
            perc += best
            meta = getattr(m, "meta", None) or {}
            try:
                from agent.weights import load_weights, shipped
                meta = load_weights(shipped(name), name).get("meta", {})
            except Exception:
                pass
            rows.append((name, best, med, meta.get("train_seconds", meta.get("seconds")), ""))
    print(f"one CPU core (torch.set_num_threads(1)), {a.frames} frames x {a.repeats} repeats")
    print(f"{'model':6} {'best ms':>8} {'median ms':>10} {'train s':>8}  note")
    for name, best, med, tr, note in rows:
        f = lambda v, d=2: "-" if v is None else f"{v:.{d}f}"
        print(f"{name:6} {f(best):>8} {f(med):>10} {f(tr, 0):>8}  {note}")
    if nav:
        total = max(nav) + perc
        print(f"per frame: slowest navigational behavior {max(nav):.2f} ms"
              + (f" + pd/lmpd {perc:.2f} ms = {total:.2f} ms (budget 5 ms)" if perc else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
