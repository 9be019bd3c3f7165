"""``behavenav datagen``: record expert demonstrations into a sharded dataset, or show one.

    behavenav datagen --behavior cf --episodes 150 --seed 0 --out data/cf --workers 2
    behavenav datagen --behavior all --episodes 1000 --out data/all --ray local
    behavenav datagen --show data/cf          # summary table + data/cf/contact_sheet.png

Rerunning an interrupted command resumes it (finished shards are kept).  See sim/datagen.py for what is
recorded and sim/dataset.py for reading it.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from agent.errors import BehavenavError

SHEET = "contact_sheet.png"
SHEET_FRAMES = 24
SHEET_COLUMNS = 6


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "datagen", help="record expert demonstrations of the behaviors into a sharded dataset",
        description="Drive the expert through episodes of each behavior in PyBullet buildings and record "
                    "camera frames with labels into compressed .npz shards plus DIR/manifest.json. "
                    "Rerun the same command to resume an interrupted run.")
    p.add_argument("--behavior", metavar="NAME|all", help="a behavior, a comma-separated list, or 'all'")
    p.add_argument("--episodes", type=int, metavar="N", help="episodes per behavior")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="dataset seed (default 0)")
    p.add_argument("--out", metavar="DIR", help="dataset folder (created if missing)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, metavar="K",
                   help="worker processes, or Ray CPUs with --ray local (default: all cores)")
    p.add_argument("--ray", metavar="ADDR", help="run shards as Ray tasks: a cluster address, or 'local'")
    p.add_argument("--offices", type=int, default=16, metavar="K", help="offices per building (default 16)")
    p.add_argument("--maps", type=int, default=50, metavar="K", help="buildings to use (default 50)")
    p.add_argument("--split", default="train", help="building split: train, val or eval (default train)")
    p.add_argument("--shard-episodes", type=int, default=16, metavar="M", help="episodes per shard (default 16)")
    p.add_argument("--no-rgb", action="store_true", help="store gray frames only (no RGB for lmpd)")
    p.add_argument("--recovery-rate", type=float, default=0.2, metavar="P",
                   help="chance per step of a perturbed recovery view (default 0.2; 0: none)")
    p.add_argument("--jitter-deg", type=float, default=5.0, metavar="DEG",
                   help="heading of the two jitter views per frame (default 5, the paper's; 0: none)")
    p.add_argument("--hard-edges", type=float, default=1.0, metavar="W",
                   help="iol/ior: draw edges whose door has a facing door or a neighbour within 2.5 m "
                        "W times as often per such cause (default 1: every edge alike)")
    p.add_argument("--overwrite", action="store_true", help="replace a dataset of other parameters in DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--show", metavar="DIR", help="print DIR's summary and write DIR/contact_sheet.png")
    p.add_argument("--perception", action="store_true",
                   help="instead of behavior episodes, render targeted views for pd and lmpd: place views and "
                        "landmark views of --maps training buildings (+ a tenth as validation) into --out")
    p.add_argument("--place-views", type=int, default=60, metavar="K",
                   help="with --perception: place-type views per building (default 60)")
    p.add_argument("--passing-views", type=int, default=4, metavar="K",
                   help="with --perception: views per picture looking along its wall, as a cf drives past "
                        "it (default 4; 0 for the data of the weights shipped before they existed)")
    p.add_argument("--sibling-share", type=float, default=0.0, metavar="F",
                   help="with --perception: share (0-1) of each training building's pictures drawn to share ground "
                        "and figure colour with another, so lmpd learns shapes (default 0, as for the shipped lmpd; README: 0.7 tried)")
    p.add_argument("--edge-views", type=int, default=0, metavar="K",
                   help="with --perception: extra views per picture of a training building with the picture cut "
                        "by the frame's left or right edge (default 0, as for the shipped lmpd)")
    p.set_defaults(func=run)

    def error(message: str):
        print(f"behavenav datagen: error: {message} (see behavenav datagen --help)", file=sys.stderr)
        sys.exit(2)
    p.error = error  # type: ignore[method-assign]
    return p


def _behaviors(text: str) -> tuple[str, ...]:
    from agent.vocabulary import BEHAVIORS
    if text.strip() == "all":
        return BEHAVIORS
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    for n in names:
        if n not in BEHAVIORS:
            raise BehavenavError(f"unknown behavior {n!r}; known behaviors: {' '.join(BEHAVIORS)} (or 'all')")
    return names


def run(args: argparse.Namespace) -> int:
    if args.show:
        return show(args.show)
    if args.perception:
        if args.out is None:
            raise BehavenavError("--perception needs --out DIR")
        if args.maps < 1 or args.place_views < 1 or args.workers < 1:
            raise BehavenavError("--maps, --place-views and --workers must be >= 1")
        if args.passing_views < 0:
            raise BehavenavError(f"--passing-views must be >= 0, got {args.passing_views}")
        if not 0.0 <= args.sibling_share <= 1.0:
            raise BehavenavError(f"--sibling-share must be from 0 to 1, got {args.sibling_share}")
        if args.edge_views < 0:
            raise BehavenavError(f"--edge-views must be >= 0, got {args.edge_views}")
        from agent.train_perception import make_perception_data
        path = make_perception_data(args.out, buildings=args.maps, seed=args.seed, offices=args.offices,
                                    workers=args.workers, place_views=args.place_views, progress=not args.quiet,
                                    passing_views=args.passing_views, sibling_share=args.sibling_share,
                                    edge_views=args.edge_views)
        print(f"perception views of {args.maps} buildings in {args.out} (manifest {path})")
        return 0
    if args.behavior is None or args.episodes is None or args.out is None:
        raise BehavenavError("give --behavior, --episodes and --out (or --show DIR)")
    from sim.datagen import DatagenConfig, generate_dataset
    cfg = DatagenConfig(behaviors=_behaviors(args.behavior), episodes=args.episodes, seed=args.seed,
                        split=args.split, maps=args.maps, offices=args.offices,
                        shard_episodes=args.shard_episodes, rgb=not args.no_rgb,
                        recovery_rate=args.recovery_rate, jitter_deg=args.jitter_deg,
                        hard_edges=args.hard_edges).check()
    if args.workers < 1:
        raise BehavenavError(f"--workers must be a whole number >= 1, got {args.workers}")
    if args.ray is not None and not args.ray.strip():
        raise BehavenavError("--ray needs an address, or 'local'")
    t0 = time.perf_counter()
    finished: list[int] = []
    try:
        m = generate_dataset(cfg, args.out, workers=args.workers, ray_address=args.ray, overwrite=args.overwrite,
                             progress=not args.quiet, on_shard=lambda meta: finished.append(meta["frames"]))
    except KeyboardInterrupt:
        print(f"behavenav datagen: kept the finished shards in {args.out}; rerun the same command to resume",
              file=sys.stderr)
        raise
    dt = time.perf_counter() - t0
    rate = f", {sum(finished) / dt:.0f} frames/s" if finished else " (all shards were already there)"
    print(f"{m['frames']} frames, {m['episodes']} episodes, {len(m['shards'])} shards in {args.out}: "
          f"{m['bytes'] / 1e6:.1f} MB, {m['bytes'] / max(m['frames'], 1) / 1e3:.1f} kB/frame; "
          f"{dt:.1f} s{rate}")
    if m["failed_episodes"]:
        print(f"note: {m['failed_episodes']} episode slots had no successful expert run in "
              f"{4} tries and were left out", file=sys.stderr)
    return 0


# ---------------------------------------------------------------------------------------------
# --show
# ---------------------------------------------------------------------------------------------

def summary_table(m: dict, folder: str | Path) -> str:
    """One screen: parameters, per-behavior counts by kind, normalisation stats, size on disk."""
    from sim.datagen import KINDS
    p = m["params"]
    rows = {b: {"episodes": 0, "frames": 0, "rgb": 0, **{k: 0 for k in KINDS}} for b in p["behaviors"]}
    for s in m["shards"]:
        r = rows[s["behavior"]]
        r["episodes"] += s["episodes"]
        r["frames"] += s["frames"]
        r["rgb"] += s["rgb_frames"]
        for k, n in s["kinds"].items():
            r[k] += n
    cols = ["episodes", "frames", *KINDS, "rgb"]
    lines = [f"dataset {folder}: {'complete' if m['complete'] else 'INCOMPLETE'}, "
             f"{len(m['shards'])}/{m['shards_total']} shards, format {m['version']}",
             f"seed {p['seed']}  split {p['split']}  buildings {len(m['maps'])} x {p['offices']} offices  "
             f"{p['shard_episodes']} episodes/shard  jitter {p['jitter_deg']:g} deg  "
             f"recovery {p['recovery_rate']:g}/step  rgb {'yes' if p['rgb'] else 'no'}",
             "", f"{'behavior':<9}" + "".join(f"{c:>10}" for c in cols)]
    for b, r in rows.items():
        lines.append(f"{b:<9}" + "".join(f"{r[c]:>10}" for c in cols))
    tot = {c: sum(r[c] for r in rows.values()) for c in cols}
    lines.append(f"{'total':<9}" + "".join(f"{tot[c]:>10}" for c in cols))
    st = m["stats"]
    if "gray" in st:
        lines += ["", f"gray   mean {st['gray']['mean']:.2f}  std {st['gray']['std']:.2f}",
                  "cmd    mean " + " ".join(f"{v:+.3f}" for v in st["cmd"]["mean"]) +
                  "  std " + " ".join(f"{v:.3f}" for v in st["cmd"]["std"]) + "   (vx m/s, vy m/s, omega rad/s)"]
        if st["rgb"]["count"]:
            lines.append("rgb    mean " + " ".join(f"{v:.1f}" for v in st["rgb"]["mean"]) +
                         "  std " + " ".join(f"{v:.1f}" for v in st["rgb"]["std"]))
    lines.append(f"disk   {m['bytes'] / 1e6:.1f} MB, {m['bytes'] / max(m['frames'], 1) / 1e3:.1f} kB/frame"
                 + (f"; {m['failed_episodes']} episode slots failed" if m["failed_episodes"] else ""))
    return "\n".join(lines)


def contact_sheet(folder: str | Path, path: str | Path, n: int = SHEET_FRAMES, columns: int = SHEET_COLUMNS) -> Path:
    """A grid of frames spread over the shards with their labels: behavior, kind, command, place type,
    and the landmark's box drawn in red (colour frames where the frame has RGB)."""
    import numpy as np
    from agent.vocabulary import BEHAVIORS, PLACE_TYPES
    from sim.datagen import KINDS
    from sim.dataset import load_shard, shard_paths
    from sim.sheet import save_sheet, tile

    shards = shard_paths(folder)
    if not shards:
        raise BehavenavError(f"{folder} has no finished shards to show")
    per = max(1, -(-n // len(shards)))
    tiles = []
    for sp in shards:
        z = load_shard(sp)
        N = len(z["gray"])
        if N == 0:
            continue
        for i in np.unique(np.linspace(0, N - 1, per + 2)[1:-1].round().astype(int))[:per]:
            ri = int(z["rgb_index"][i])
            vx, vy, w = z["cmd"][i]
            pt = int(z["place_type"][i])
            lm = (f"lm {z['landmark'][i]} {z['landmark_place'][i]} {z['landmark_pixels'][i]}px"
                  if z["landmark"][i] >= 0 else "no landmark")
            text = (f"{BEHAVIORS[z['behavior'][i]]} {KINDS[z['kind'][i]]} {'rgb' if ri >= 0 else 'gray'}"
                    f"  b{z['building'][i]} e{z['episode'][i]} s{z['step'][i]}\n"
                    f"cmd {vx:+.2f} {vy:+.2f} {w:+.2f}\n"
                    f"{PLACE_TYPES[pt] if pt >= 0 else '?'}  {lm}")
            tiles.append(tile(z["rgb"][ri] if ri >= 0 else z["gray"][i], text,
                              z["landmark_box"][i] if z["landmark"][i] >= 0 else None))
            if len(tiles) >= n:
                break
        if len(tiles) >= n:
            break
    return save_sheet(tiles, path, columns)


def show(folder: str) -> int:
    from sim.dataset import read_manifest
    m = read_manifest(folder)
    print(summary_table(m, folder))
    if m["frames"]:
        print(f"contact sheet: {contact_sheet(folder, Path(folder) / SHEET)}")
    return 0
