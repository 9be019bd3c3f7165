"""``behavenav eval missions``: the paper's Table 3, vision-only missions on unseen buildings.

``--maps M`` evaluation buildings (``building_seed('eval', i)``, never used for training) with their
pictures redrawn from the held-out landmark designs (as ``eval perception`` does: the memory must
recognise designs the lmpd network never saw), ``--missions K`` missions each between two random
offices, from a random pose in the start office (deterministic in ``--seed``).  Each building gets one
guided tour (:func:`sim.tour.build_memory`) that writes its landmark memory, then the missions run with
:func:`agent.missions.run_mission`.  A mission succeeds when the robot really stands in the goal office
at the end.  Buildings are independent: ``--workers`` processes (spawn) or Ray tasks (``--ray``).
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import re
import sys
import time
from pathlib import Path

import numpy as np

from agent.errors import BehavenavError

OFFICES = 16
PAPER = {"success": 81.2, "mean_activations": 8.3}


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("missions", help="vision-only missions between random offices on eval buildings (Table 3)",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--maps", type=int, default=10, metavar="M", help="evaluation buildings (default 10)")
    p.add_argument("--missions", type=int, default=5, metavar="K", help="missions per building (default 5)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the missions (default 0)")
    p.add_argument("--offices", type=int, default=OFFICES, metavar="N", help=f"offices per building (default {OFFICES})")
    p.add_argument("--workers", type=int, default=1, metavar="W", help="worker processes (default 1)")
    p.add_argument("--ray", default=None, metavar="ADDR", help="run buildings as Ray tasks: a cluster address, or 'local'")
    p.add_argument("--weights", default=None, metavar="DIR", help="folder of behavior weight files (default: shipped)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the report as JSON here")
    p.add_argument("--png-dir", default=None, metavar="DIR", help="write a map PNG of every failed mission here")
    p.add_argument("--no-replan", action="store_true", help="do not re-localise and re-plan (the paper's executor)")
    prior = p.add_mutually_exclusive_group()
    prior.add_argument("--map-prior", dest="map_prior", action="store_true", default=False,
                       help="let the executor also use the graph's cf lengths and positions (odometry stops, "
                            "metric wrong-way check; not perception alone)")
    prior.add_argument("--no-map-prior", dest="map_prior", action="store_false",
                       help="perception and the behaviors alone (the default)")
    p.add_argument("--split", choices=("eval", "val"), default="eval",
                   help="buildings: eval (reported) or val (for tuning run-time settings; default eval)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


def mission_jobs(maps: int, missions: int, seed: int, offices: int, split: str = "eval") -> list[dict]:
    """One job per building: its seed and its missions (start, goal, start-pose seed), fixed by ``seed``."""
    from sim.floorplan import generate
    from sim.splits import building_seed
    jobs = []
    for i in range(maps):
        bseed = building_seed(split, i)
        ids = [o.id for o in generate(bseed, offices).offices]
        rng = np.random.default_rng([seed, bseed])
        ms = []
        for k in range(missions):
            a, b = rng.choice(len(ids), size=2, replace=False)
            ms.append({"index": k, "start": ids[int(a)], "goal": ids[int(b)], "pose_seed": int(rng.integers(2 ** 31))})
        jobs.append({"building": bseed, "map": i, "offices": offices, "missions": ms})
    return jobs


def failure_cause(failure: str | None) -> str | None:
    """A failure text without place names, so that causes can be counted."""
    if failure is None:
        return None
    return re.sub(r"\s+", " ", re.sub(r"\b(?:EO|O|C|J|H)\d+[a-z]?\b", "", failure)).replace(" ,", ",").strip()


def run_building(job: dict, weights=None, png_dir: str | None = None, replan: bool = True,
                 map_prior: bool = False) -> list[dict]:
    """All missions of one building in one World; one result dict per mission."""
    import torch
    from agent.ground_truth import behavioral_graph
    from agent.missions import build_memory, run_mission
    from agent.planner import activations, plan_route
    from agent.train_perception import perception_building
    from sim.locate import office_start_pose
    from sim.world import World
    torch.set_num_threads(1)
    plan = perception_building(job["building"], "eval", job["offices"])
    graph = behavioral_graph(plan)
    out = []
    with World(plan) as world:
        t0 = time.perf_counter()
        memory = build_memory(world, graph, seed=job["building"])
        tour_s = time.perf_counter() - t0
        for m in job["missions"]:
            route = plan_route(graph, m["start"], m["goal"])
            t0 = time.perf_counter()
            r = run_mission(world, graph, route, start_place=m["start"], memory=memory, weights=weights, replan=replan,
                            map_prior=map_prior,
                            start_pose=office_start_pose(plan, m["start"], m["pose_seed"]))
            secs = time.perf_counter() - t0
            rec = {"map": job["map"], "building": job["building"], **m, "success": r.success,
                   "failure": r.failure, "cause": failure_cause(r.failure), "true_place": r.true_place,
                   "believed_place": r.believed_place, "planned_activations": activations(route),
                   "activations": len(r.activations), "steps": r.steps, "replans": r.replans, "seconds": round(secs, 2),
                   "tour_seconds": round(tour_s, 2),
                   "ended": [[a.behavior, a.steps, a.ended_by, a.ok] for a in r.activations]}
            if png_dir and not r.success:
                from agent.graph import format_triplet
                from sim.map_png import save_map_png
                path = Path(png_dir) / f"map{job['map']:03d}-mission{m['index']:02d}.png"
                last = r.activations[-1] if r.activations else None
                title = (f"eval map {job['map']} (seed {job['building']}): {m['start']} -> {m['goal']}: {r.failure}; "
                         f"really at {r.true_place}" + (f"; last {last.behavior} {format_triplet(last.triplets[0])}.." if last else ""))
                path.parent.mkdir(parents=True, exist_ok=True)
                save_map_png(plan, path, graph=graph, trajectory=r.trajectory, title=title)
                rec["png"] = str(path)
            out.append(rec)
    return out


def _building_task(args) -> list[dict]:
    job, weights, png_dir, replan, map_prior = args
    return run_building(job, weights, png_dir, replan, map_prior)


def evaluate(maps: int = 10, missions: int = 5, seed: int = 0, offices: int = OFFICES, workers: int = 1,
             ray_address: str | None = None, weights=None, png_dir: str | None = None, replan: bool = True,
             progress: bool = True, split: str = "eval", map_prior: bool = False) -> dict:
    """Run every mission; the report dict (see :func:`summarise`)."""
    from tqdm import tqdm
    from sim.ray_tasks import ray_results
    for name, v in (("--maps", maps), ("--missions", missions), ("--workers", workers), ("--offices", offices)):
        if v < 1:
            raise BehavenavError(f"{name} must be >= 1, got {v}")
    if ray_address is not None and not ray_address.strip():
        raise BehavenavError("--ray needs an address, or 'local'")
    t0 = time.perf_counter()
    jobs = mission_jobs(maps, missions, seed, offices, split)
    tasks = [(j, weights, png_dir, replan, map_prior) for j in jobs]
    results: list[dict] = []
    bar = tqdm(total=maps * missions, desc="eval missions", unit="mission", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    try:
        if ray_address is not None:
            it = ray_results(_building_task, [(t,) for t in tasks], workers, ray_address)
        elif workers == 1:
            it = (_building_task(t) for t in tasks)
        else:
            pool = mp.get_context("spawn").Pool(workers)
            it = pool.imap_unordered(_building_task, tasks)
        for res in it:
            results += res
            bar.update(len(res))
            ok = sum(r["success"] for r in results)
            bar.set_postfix(success=f"{ok}/{len(results)}")
        if ray_address is None and workers > 1:
            pool.close()
            pool.join()
    finally:
        bar.close()
    results.sort(key=lambda r: (r["map"], r["index"]))
    return summarise(results, seed=seed, maps=maps, offices=offices, seconds=time.perf_counter() - t0, replan=replan,
                     split=split, map_prior=map_prior)


def summarise(results: list[dict], **info) -> dict:
    """``{"missions", "success", "success_rate", "mean_activations", "mean_steps", "failures": {cause: n}, ...}``."""
    from agent.executor import BY_ODOMETRY
    n = len(results)
    failures: dict[str, int] = {}
    for r in results:
        if not r["success"]:
            failures[r["cause"] or "unknown"] = failures.get(r["cause"] or "unknown", 0) + 1
    steps = sum(r["steps"] for r in results)
    secs = sum(r["seconds"] for r in results)
    return {"missions": n, "success": sum(r["success"] for r in results),
            "success_rate": sum(r["success"] for r in results) / max(1, n),
            "mean_activations": float(np.mean([r["activations"] for r in results])) if n else 0.0,
            "mean_planned_activations": float(np.mean([r["planned_activations"] for r in results])) if n else 0.0,
            "mean_steps": float(np.mean([r["steps"] for r in results])) if n else 0.0,
            "replans": sum(r["replans"] for r in results),
            # cf activations the map's length prior ended (odometry), of all cf activations
            "cf_ended_by_odometry": sum(a[0] == "cf" and a[2].startswith(BY_ODOMETRY) for r in results for a in r["ended"]),
            "cf_activations": sum(a[0] == "cf" for r in results for a in r["ended"]),
            "failures": dict(sorted(failures.items(), key=lambda kv: -kv[1])),
            "steps_per_second": steps / secs if secs else None,
            "mean_mission_seconds": secs / max(1, n),
            "designs": "held out (design % 5 == 0)", "paper": PAPER,
            **{k: (round(v, 1) if isinstance(v, float) else v) for k, v in info.items()},
            "results": results}


def format_report(r: dict) -> str:
    where = "validation" if r.get("split") == "val" else "evaluation"
    lines = [f"missions on {r['maps']} {where} buildings ({r['offices']} offices, held-out landmark designs), seed {r['seed']}"
             + ("" if r.get("replan", True) else ", no re-planning")
             + (", with the map prior" if r.get("map_prior") else ""),
             "",
             f"{'':24}{'ours':>10}{'paper':>10}",
             f"{'success':24}{100 * r['success_rate']:>9.1f}%{PAPER['success']:>9.1f}%   ({r['success']}/{r['missions']})",
             f"{'activations / mission':24}{r['mean_activations']:>10.1f}{PAPER['mean_activations']:>10.1f}"
             f"   (planned {r['mean_planned_activations']:.1f})",
             f"{'steps / mission':24}{r['mean_steps']:>10.0f}{'-':>10}",
             f"{'re-plans':24}{r['replans']:>10}{'-':>10}",
             f"{'cf ended by odometry':24}{r['cf_ended_by_odometry']:>10}{'-':>10}   (of {r['cf_activations']} cf activations)"]
    if r["failures"]:
        w = max(len(c) for c in r["failures"])
        lines += ["", f"{'failure cause':<{w}}  missions"]
        lines += [f"{c:<{w}}  {k:>8}" for c, k in r["failures"].items()]
    sps = r.get("steps_per_second")
    lines += ["", f"({r['seconds']} s; {sps:.0f} control steps/s, {r['mean_mission_seconds']:.1f} s per mission)" if sps
              else f"({r['seconds']} s)"]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    report = evaluate(args.maps, args.missions, args.seed, args.offices, args.workers, args.ray, args.weights,
                      args.png_dir, replan=not args.no_replan, progress=not args.quiet, split=args.split,
                      map_prior=args.map_prior)
    print(format_report(report))
    if args.json:
        from agent.reports import write_json_report
        write_json_report(args.json, report)
    return 0
