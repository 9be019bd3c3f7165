"""Benchmark: English -> plan on the Zang et al. (2018) human instructions.

    python benchmarks/translate_zang.py --split dev [--limit N] [--data DIR] [--show-misses K]

Prints exact match (plan == gold), goal match, skeleton match (plans equal once ``cf`` is dropped),
the share with an error, and instructions per second (parse + ground, one core, maps loaded and the
parser compiled before the clock starts; best of --repeat runs, since the machine may be shared;
CPU time of this process is printed too, as it is what a busy shared machine distorts least).
Deterministic: no randomness anywhere.  Each run starts from fresh graph indexes' caches only on the
first repeat; later repeats reuse the per-graph caches (chains, place matches), as a long-running
translator would.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agent.graph import load_graph  # noqa: E402
from grammar.ground import GraphIndex  # noqa: E402
from grammar.parse import parser  # noqa: E402
from grammar.translate import translate  # noqa: E402

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "zang"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", default="dev", help="dev, train or any <name>.jsonl in --data")
    ap.add_argument("--limit", type=int, default=None, help="only the first N instructions")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA, help="folder with <split>.jsonl and maps/")
    ap.add_argument("--show-misses", type=int, default=0, metavar="K", help="print K goal misses")
    ap.add_argument("--repeat", type=int, default=3, help="timing runs; the fastest is reported")
    args = ap.parse_args(argv)

    path = args.data / f"{args.split}.jsonl"
    rows = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]
    rows = rows[: args.limit] if args.limit else rows
    maps = {m: GraphIndex(load_graph(args.data / "maps" / f"{m}.json")) for m in sorted({r["map"] for r in rows})}
    parser()  # compile once, outside the timing

    exact = goal = skel = errors = 0
    misses = []
    runs, cpu = [], []
    for _ in range(max(1, args.repeat)):  # best of N: the machine is shared, the minimum is the code's speed
        t0, c0 = time.perf_counter(), time.process_time()
        outs = [translate(r["instruction"], maps[r["map"]], r["start"]) for r in rows]
        runs.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    seconds = min(runs)
    for r, out in zip(rows, outs):
        behaviors = [b for _, b, _ in out["plan"]]
        exact += behaviors == r["gold_behaviors"] and [p[2] for p in out["plan"]] == r["gold_nodes"][1:]
        goal += out["goal"] == r["goal"]
        skel += [b for b in behaviors if b != "cf"] == r["skeleton"]
        errors += out["error"] is not None
        if out["goal"] != r["goal"] and len(misses) < args.show_misses:
            misses.append((r, out))
    n = len(rows)
    for r, out in misses:
        print(f"- {r['id']} {r['map']} {r['start']}->{r['goal']} got {out['goal']} | {r['instruction']}\n"
              f"  gold: {' '.join(r['gold_behaviors'])}\n  ours: {' '.join(b for _, b, _ in out['plan'])}"
              f"  error: {out['error']}")
    print(f"split={args.split} n={n} exact={exact / n:.1%} goal={goal / n:.1%} skeleton={skel / n:.1%} "
          f"errors={errors / n:.1%} rate={n / seconds:.0f} instructions/s wall, "
          f"{n / min(cpu):.0f}/s of CPU time (one core; first run, cold per-map caches: "
          f"{n / runs[0]:.0f}/s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
