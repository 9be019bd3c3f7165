"""``behavenav eval behaviors``: the paper's Table 2 (navigational part), closed loop on unseen buildings.

    behavenav eval behaviors --trials 100 --seed 0 --json /tmp/bn-train/behaviors.json
    behavenav eval behaviors --behavior oo cf --trials 20 --weights /tmp/bn-train/run1

Each trial: an **eval** building (``sim.splits``, never a training building), an episode from
:func:`sim.episodes.sample_episode` (``oo``/``oio`` start anywhere in the office with any heading), the
learned behavior driving the PyBullet World from its camera images alone, and the episode's semantic
:func:`sim.episodes.success` predicate checked after every step (standing in for the perception cue that
ends a behavior in the executor) until it holds or the step limit runs out.  The limit is
``STEP_BASE + STEP_FACTOR`` times the steps a straight drive from start to goal takes at full speed.

A name given to ``--behavior`` may be a family (``oo``: trials alternate ``ool``/``oor``) or a single
behavior (``oor``).  ``--json`` writes ``{"behaviors": {"cf": {"trials": 100, "success": 99, ...}, ...},
"trials": [...]}``.  Trials are a function of ``--seed`` and the trial index only, so results do not
depend on ``--workers``.  ``--png-dir DIR`` draws each failed trial (map, trajectory, start and goal);
``--split val`` runs the same trials on validation buildings, to tune run-time settings without
looking at the eval buildings.

``io`` starts where the executor's ``cf`` hands over (``--io-starts handover``, the default:
:data:`sim.episodes.IO_HANDOVER`, 0-2 m before the door, measured in val missions); ``--io-starts wide``
is the training range (0.5 m past the door to 2.5 m before it), a stress test: from past the door, or
2.5 m before it with another door nearer, one frame cannot say which door is meant.
"""
from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agent.errors import BehavenavError
from agent.vocabulary import BEHAVIORS, FAMILY_OF

FAMILIES: tuple[str, ...] = ("cf", "io", "oo", "ch", "cc", "oio")
#: Table 2 of the paper (oo: random starts; 96% with the start restricted to face the door)
PAPER = {"cf": "100", "io": "100", "oo": "67 (oo-b 96)", "ch": "100", "cc": "100", "oio": "-"}
STEP_BASE = 100
STEP_FACTOR = 3.0
BUILDINGS = 20      # eval buildings used (trials cycle over those that have the behavior)
OFFICES = 16


def _io_starts() -> dict[str, tuple[float, float]]:
    from sim.episodes import IO_HANDOVER, IO_WIDE
    return {"handover": IO_HANDOVER, "wide": IO_WIDE}


IO_STARTS = ("handover", "wide")


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "behaviors", help="closed-loop success of the navigational behaviors on eval buildings (Table 2)",
        description="Run each learned navigational behavior closed loop in PyBullet on evaluation "
                    "buildings from sampled episode starts and count the trials that end in success.")
    p.add_argument("--trials", type=int, default=100, metavar="N", help="trials per behavior (default 100)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the trials (default 0)")
    p.add_argument("--behavior", nargs="+", default=None, metavar="NAME",
                   help=f"families ({' '.join(FAMILIES)}) or behaviors ({' '.join(BEHAVIORS)}); default: all families")
    p.add_argument("--weights", default=None, metavar="DIR", help="folder of <family>.pt (default: shipped weights)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the results as JSON here")
    p.add_argument("--workers", type=int, default=1, metavar="K", help="worker processes (default 1)")
    p.add_argument("--buildings", type=int, default=BUILDINGS, metavar="B",
                   help=f"eval buildings to cycle over (default {BUILDINGS})")
    p.add_argument("--offices", type=int, default=OFFICES, metavar="K", help=f"offices per building (default {OFFICES})")
    p.add_argument("--split", default="eval", choices=("eval", "val"),
                   help="buildings: eval (default, the reported figures) or val (for tuning, never reported)")
    p.add_argument("--png-dir", default=None, metavar="DIR",
                   help="write a top-down PNG of each failed trial's trajectory here")
    p.add_argument("--io-starts", default="handover", choices=tuple(IO_STARTS),
                   help="io start range: handover (default; where the executor's cf hands over, 0-2 m before "
                        "the door) or wide (the training range, 0.5 m past to 2.5 m before)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


def _names(given: list[str] | None) -> list[str]:
    names = list(given) if given else list(FAMILIES)
    for n in names:
        if n not in FAMILIES and n not in BEHAVIORS:
            raise BehavenavError(f"unknown behavior {n!r}; accepted: families {' '.join(FAMILIES)} "
                                 f"or behaviors {' '.join(BEHAVIORS)}")
    if len(set(names)) != len(names):
        raise BehavenavError(f"behavior listed twice: {' '.join(names)}")
    return names


def _members(name: str) -> list[str]:
    """The behaviors a name stands for: a family's members, or the behavior itself."""
    return [b for b in BEHAVIORS if FAMILY_OF[b] == name] if name in FAMILIES else [name]


_PLANS: dict[tuple[int, int], Any] = {}


def _plan(seed: int, offices: int):
    from agent.ground_truth import behavioral_graph
    from sim.floorplan import generate
    key = (seed, offices)
    if key not in _PLANS:
        plan = generate(seed, offices)
        _PLANS[key] = (plan, behavioral_graph(plan), {b for _, _, b in behavioral_graph(plan).edges(data="behavior")})
    return _PLANS[key]


def trial_jobs(names: list[str], trials: int, seed: int, buildings: int, offices: int,
               split: str = "eval", io_starts: str = "handover") -> list[dict]:
    """Every trial as a plain dict (key, behavior, building seed, episode seed), in a fixed order;
    ``split`` "val" gives the same trials on validation buildings (to tune run-time settings there);
    ``io_starts`` names the io start range (:data:`IO_STARTS`)."""
    from sim.splits import building_seed
    if io_starts not in IO_STARTS:
        raise BehavenavError(f"unknown io start range {io_starts!r}; accepted: {' '.join(IO_STARTS)}")
    window = list(_io_starts()[io_starts])
    jobs = []
    for name in names:
        members = _members(name)
        for i in range(trials):
            b = members[i % len(members)]
            for k in range(buildings):
                bseed = building_seed(split, (i + k) % buildings)
                if b in _plan(bseed, offices)[2]:
                    break
            else:
                raise BehavenavError(f"none of the {buildings} {split} buildings of {offices} offices has a "
                                     f"{b!r} edge; use more --buildings")
            ss = np.random.SeedSequence([seed, BEHAVIORS.index(b), i])
            jobs.append({"key": name, "behavior": b, "index": i, "building": bseed,
                         "episode_seed": int(ss.generate_state(1)[0] & 0x7FFFFFFF), "offices": offices,
                         "io_window": window})
    return jobs


_WORLD: dict[str, Any] = {}


def _world(building: int, offices: int):
    from sim.world import World
    key = (building, offices)
    if _WORLD.get("key") != key:
        if "world" in _WORLD:
            _WORLD["world"].close()
        plan, graph, _ = _plan(building, offices)
        _WORLD.update(key=key, world=World(plan), plan=plan, graph=graph)
    return _WORLD["plan"], _WORLD["graph"], _WORLD["world"]


def run_trial(job: dict, weights: str | None) -> dict:
    """One closed-loop run; the result dict adds success, steps, collisions and the final pose."""
    from agent.behaviors import load_behavior
    from sim.episodes import sample_episode, success
    from sim.robot import CONTROL_DT, MAX_VX
    plan, graph, world = _world(job["building"], job["offices"])
    ep = sample_episode(plan, job["behavior"], job["episode_seed"], graph,
                        io_window=tuple(job.get("io_window", _io_starts()["handover"])))
    beh = load_behavior(job["behavior"], weights)
    beh.reset()
    dist = math.hypot(ep.goal[0] - ep.start[0], ep.goal[1] - ep.start[1])
    limit = int(STEP_BASE + STEP_FACTOR * dist / (MAX_VX * CONTROL_DT))
    world.reset_robot(*ep.start)
    ok, collisions, steps = False, 0, 0
    path = [(round(ep.start[0], 3), round(ep.start[1], 3))]
    for steps in range(1, limit + 1):
        r = world.step(*beh.act(world.camera_gray()))
        collisions += bool(r.collided)
        path.append((round(r.pose[0], 3), round(r.pose[1], 3)))
        if success(job["behavior"], plan, r.pose, ep.edge, graph):
            ok = True
            break
    return {**job, "edge": list(ep.edge), "start": list(ep.start), "goal": list(ep.goal), "success": ok,
            "steps": steps, "limit": limit, "collisions": collisions,
            "final_pose": [round(v, 3) for v in world.pose()], "path": path}


def failure_pngs(results: list[dict], folder: str | Path, scale: float = 40.0) -> list[Path]:
    """A top-down PNG per failed trial in ``folder`` (``<behavior>-<index>.png``): the map around the
    trajectory (magenta, start and end marked), the goal pose as a green arrow, and a title line --
    where failures start and what the robot did there."""
    from PIL import Image, ImageDraw
    from sim.map_png import render_map
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BehavenavError(f"cannot create --png-dir {folder}: {exc.strerror or exc}") from None
    out = []
    for r in results:
        if r["success"]:
            continue
        plan = _plan(r["building"], r["offices"])[0]
        img = render_map(plan, trajectory=r["path"], scale_px_per_m=scale)
        b = plan.bounds
        map_w, map_h = math.ceil((b.x1 - b.x0) * scale), math.ceil((b.y1 - b.y0) * scale)
        top = img.height - map_h - 16 - (max(12, map_w // 220) + 8) - 6      # render_map's layout
        px = lambda x, y: (16 + (x - b.x0) * scale, top + (b.y1 - y) * scale)
        d = ImageDraw.Draw(img)
        gx, gy, gh = r["goal"]
        x0, y0 = px(gx, gy)
        x1, y1 = px(gx + 0.8 * math.cos(gh), gy + 0.8 * math.sin(gh))
        d.line([x0, y0, x1, y1], fill=(0, 170, 0), width=5)
        d.ellipse([x0 - 6, y0 - 6, x0 + 6, y0 + 6], outline=(0, 170, 0), width=3)
        sx, sy, sh = r["start"]
        x0, y0 = px(sx, sy)
        d.line([x0, y0, *px(sx + 0.6 * math.cos(sh), sy + 0.6 * math.sin(sh))], fill=(0, 0, 200), width=4)
        pts = [px(*q) for q in r["path"]] + [px(gx, gy)]
        m = 4.0 * scale
        box = (max(0, int(min(p[0] for p in pts) - m)), max(top, int(min(p[1] for p in pts) - m)),
               min(img.width, int(max(p[0] for p in pts) + m)), min(img.height, int(max(p[1] for p in pts) + m)))
        crop = img.crop(box)
        title = (f"{r['behavior']} #{r['index']} bldg {r['building']} {r['edge'][0]}->{r['edge'][1]}: failed, "
                 f"{r['steps']} steps, {r['collisions']} collisions (blue: start heading, green: goal)")
        canvas = Image.new("RGB", (max(crop.width, 8 * len(title)), crop.height + 22), "white")
        canvas.paste(crop, (0, 22))
        ImageDraw.Draw(canvas).text((4, 4), title, fill=(0, 0, 0))
        path = folder / f"{r['behavior']}-{r['index']:03d}.png"
        canvas.save(path)
        out.append(path)
    return out


def _group(args) -> list[dict]:
    jobs, weights = args
    import torch
    torch.set_num_threads(1)
    return [run_trial(j, weights) for j in jobs]


def evaluate(names: list[str], trials: int, seed: int = 0, weights: str | None = None, workers: int = 1,
             buildings: int = BUILDINGS, offices: int = OFFICES, progress: bool = True,
             split: str = "eval", io_starts: str = "handover") -> dict:
    """Run all trials; return ``{"behaviors": {name: {trials, success, ...}}, "trials": [...]}``."""
    from tqdm import tqdm
    from agent.behaviors import load_net
    if trials < 1:
        raise BehavenavError(f"--trials must be >= 1, got {trials}")
    if workers < 1:
        raise BehavenavError(f"--workers must be >= 1, got {workers}")
    for fam in sorted({FAMILY_OF[b] for n in names for b in _members(n)}):
        load_net(fam, weights)            # a missing or bad weight file fails now, with its name
    t0 = time.perf_counter()
    jobs = trial_jobs(names, trials, seed, buildings, offices, split, io_starts)
    groups: dict[int, list[dict]] = {}
    for j in jobs:                          # one group per building: one World build each
        groups.setdefault(j["building"], []).append(j)
    chunks = []
    for g in groups.values():               # split big groups so that workers share the load
        step = max(1, math.ceil(len(g) / max(1, workers * 2))) if workers > 1 else len(g)
        chunks += [g[k:k + step] for k in range(0, len(g), step)]
    results: list[dict] = []
    bar = tqdm(total=len(jobs), desc="eval behaviors", unit="trial", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    try:
        if workers == 1:
            import torch
            threads = torch.get_num_threads()
            torch.set_num_threads(1)
            try:
                for c in chunks:
                    for j in c:
                        results.append(run_trial(j, weights))
                        bar.update(1)
            finally:
                torch.set_num_threads(threads)
        else:
            with mp.get_context("spawn").Pool(workers) as pool:
                for res in pool.imap_unordered(_group, [(c, weights) for c in chunks]):
                    results += res
                    bar.update(len(res))
    finally:
        bar.close()
        if "world" in _WORLD:
            _WORLD.pop("world").close()
            _WORLD.clear()
    order = {(j["key"], j["index"]): k for k, j in enumerate(jobs)}
    results.sort(key=lambda r: order[(r["key"], r["index"])])
    table = {}
    for name in names:
        rs = [r for r in results if r["key"] == name]
        table[name] = {"trials": len(rs), "success": sum(r["success"] for r in rs),
                       "collision_trials": sum(r["collisions"] > 0 for r in rs),
                       "mean_steps": round(float(np.mean([r["steps"] for r in rs])), 1),
                       "per_behavior": {b: {"trials": sum(r["behavior"] == b for r in rs),
                                            "success": sum(r["success"] for r in rs if r["behavior"] == b)}
                                        for b in _members(name)}}
    return {"behaviors": table, "seed": seed, "weights": weights or "shipped", "split": split,
            "io_starts": {"name": io_starts, "metres_before_door": list(_io_starts()[io_starts])},
            "buildings": buildings, "offices": offices, "step_limit": f"{STEP_BASE} + {STEP_FACTOR} x straight-line steps",
            "seconds": round(time.perf_counter() - t0, 1), "trials": results}


def format_table(res: dict) -> str:
    rows = [("behavior", "trials", "success", "%", "paper %")]
    for name, r in res["behaviors"].items():
        pct = 100.0 * r["success"] / max(r["trials"], 1)
        rows.append((name, str(r["trials"]), str(r["success"]), f"{pct:.0f}", PAPER.get(name, "-")))
    w = [max(len(r[i]) for r in rows) for i in range(5)]
    lines = ["  ".join(c.ljust(w[i]) if i == 0 else c.rjust(w[i]) for i, c in enumerate(r)) for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    names = _names(args.behavior)
    res = evaluate(names, args.trials, args.seed, args.weights, args.workers, args.buildings, args.offices,
                   progress=not args.quiet, split=args.split, io_starts=args.io_starts)
    print(format_table(res))
    io = ""
    if any(FAMILY_OF[b] == "io" for n in names for b in _members(n)):
        lo, hi = res["io_starts"]["metres_before_door"]
        io = f"; io starts {args.io_starts}: {lo:g} to {hi:g} m before the door"
    print(f"({res['seconds']} s; {args.split} buildings, seed {args.seed}, weights {res['weights']}{io})")
    if args.png_dir:
        pngs = failure_pngs(res["trials"], args.png_dir)
        print(f"{len(pngs)} PNGs of failed trials in {args.png_dir}")
    if args.json:
        from agent.reports import write_json_report
        write_json_report(args.json, res)
    return 0
