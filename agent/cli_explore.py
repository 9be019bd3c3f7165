"""``behavenav explore``: the robot explores a building by itself, then its graph is scored.

    behavenav explore --seed 1000000 --offices 8 --graph-out g.json --png diff.png --json score.json

This is the caller's side, which owns the World: it puts the robot in an office, hands the explorer a
:class:`sim.body.SimBody` (camera and commands only), and afterwards scores the learned graph against
the ground truth with :mod:`agent.graph_score`.  To match the explorer's picture names (``L3``) to
ground-truth places it replays, from the true poses it recorded, the views each picture was written
from and reads which landmark covers the written image region in the segmentation mask.  None of this
reaches the explorer.  ``--json`` writes ``{"precision", "recall", "per_behavior", "activations",
"steps", "seconds", "untried", "failed", ...}``; ``--memory-out`` the lmpd memory (``.npz``).
"""
from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

import numpy as np

from agent.errors import BehavenavError

DEFAULT_OFFICES = 8


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "explore", help="explore a building with the robot's own behaviors and perception; score the graph",
        description="The robot starts in an office and builds the behavioral graph of the building from "
                    "its camera alone; the graph is then compared with the ground truth.")
    p.add_argument("--seed", type=int, required=True, metavar="N", help="building seed")
    p.add_argument("--offices", type=int, default=DEFAULT_OFFICES, metavar="K",
                   help=f"offices in the building (default {DEFAULT_OFFICES})")
    p.add_argument("--start", default="O1", metavar="OFFICE", help="office the robot starts in (default O1)")
    p.add_argument("--graph-out", default=None, metavar="FILE", help="write the learned graph (.json or triplet text)")
    p.add_argument("--memory-out", default=None, metavar="FILE", help="write the learned landmark memory (.npz)")
    p.add_argument("--png", default=None, metavar="PATH", help="PNG of the differences from the ground truth")
    p.add_argument("--json", default=None, metavar="PATH", help="write the score as JSON here")
    p.add_argument("--trajectory-png", default=None, metavar="PATH",
                   help="PNG of the robot's whole path, numbered where each activation ended (red: no result)")
    p.add_argument("--max-activations", type=int, default=None, metavar="A",
                   help="activation budget (default 30 per office + 60)")
    p.add_argument("--max-steps", type=int, default=None, metavar="S",
                   help="control-step budget (default 2500 per office + 5000)")
    p.add_argument("--quiet", action="store_true", help="do not print each activation")
    p.set_defaults(func=run)
    return p


class _PoseLog:
    """Wraps a SimBody: the true pose after every command, for the scorer's landmark table only."""

    def __init__(self, body, world) -> None:
        self.body, self.world = body, world
        self.poses = [tuple(world.pose())]

    def observe(self):
        return self.body.observe()

    def act(self, vx: float, vy: float, omega: float):
        fb = self.body.act(vx, vy, omega)
        self.poses.append(tuple(self.world.pose()))
        return fb


def landmark_table(world, poses: list, writes: list[tuple[str, list[int], list[int]]]) -> dict[str, str]:
    """Explorer picture name -> ground-truth place of the landmark under the written image regions."""
    here = world.pose()
    table: dict[str, str] = {}
    try:
        for name, frames, regions in writes:
            votes = landmark_votes(world, poses, frames, regions)
            if votes:
                table[name] = votes.most_common(1)[0][0]
    finally:
        world.reset_robot(*here)
    return table


def landmark_votes(world, poses: list, frames: list[int], regions: list[int | None]) -> Counter:
    """Ground-truth place -> pixels of its landmark under image region ``regions[i]`` seen from
    ``poses[frames[i]]`` (the simulator's segmentation; for scoring only).  Moves the robot."""
    from agent.explore import region_box
    lmp = {lm.id: lm.place for lm in world.plan.landmarks}
    body_to_lm = {b: lid for lid, b in world.landmark_bodies.items()}
    votes: Counter = Counter()
    for step, region in zip(frames, regions):
        if step >= len(poses) or region is None:
            continue
        world.reset_robot(*poses[step])
        _, seg = world.render()
        x0, y0, x1, y1 = region_box(region, 8, 10)
        ids, counts = np.unique(np.asarray(seg)[y0:y1, x0:x1], return_counts=True)
        for b, n in zip(ids.tolist(), counts.tolist()):
            if b in body_to_lm:
                votes[lmp[body_to_lm[b]]] += n
    return votes


def picture_past_right(graph, truth, plan, match: dict, table: dict) -> dict[str, int]:
    """How many of the learned door points' ``picture_past`` entries (agent.explore.PICTURE_PAST) say
    what the building has: ``right`` of ``learned`` (one on a door point or of a picture that matches
    no place of the building counts as not right)."""
    from agent.executor import hangs_past
    from sim.tour import picture_sides
    sides, out = picture_sides(plan), {"learned": 0, "right": 0}
    for node, attrs in graph.nodes(data=True):
        for picture, past in (attrs.get("picture_past") or {}).items():
            out["learned"] += 1
            t = truth.nodes[match[node]] if match.get(node) in truth else {}
            place = table.get(picture)
            if t.get("direction") in ("r", "l") and place in sides:
                out["right"] += hangs_past(sides[place], t["direction"]) == bool(past)
    return out


def budgets(offices: int) -> tuple[int, int]:
    """The default activation and step budgets of exploring a building of ``offices`` offices."""
    return 30 * offices + 60, 2500 * offices + 5000


def explore_building(seed: int, offices: int = DEFAULT_OFFICES, start: str = "O1", *, max_activations=None,
                     max_steps=None, on_event=None, pose_seed: int = 0) -> dict:
    """Explore one building from ``start`` and score the result; returns the score dict plus
    ``graph``, ``memory``, ``plan``, ``truth``, ``landmark_places`` (not JSON) under ``_objects``."""
    import torch
    from agent.explore import Explorer
    from agent.graph import cut_off_offices
    from agent.graph_score import score_graph
    from agent.ground_truth import behavioral_graph
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.locate import office_start_pose
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(seed, offices)
    truth = behavioral_graph(plan)
    if start not in truth or truth.nodes[start]["kind"] != "office":
        raise BehavenavError(f"--start {start!r} is not an office of this building; offices are O1..O{offices}")
    world = World(plan)
    t0 = time.perf_counter()
    try:
        world.reset_robot(*office_start_pose(plan, start, pose_seed))
        body = _PoseLog(SimBody(world), world)
        writes: list = []
        same: list = []                             # pictures found by their keys to be written ones
        ends: list[tuple[int, int, bool]] = []      # (pose index, activation number, recorded something)

        def events(e):
            if e.kind == "activation":
                ends.append((len(body.poses) - 1, e.index, bool(e.ok)))
            if e.kind == "wrote":
                writes.append((e.place, list(e.frames), list(e.regions)))
            if e.kind == "same keys":
                same.append((e.place, list(e.frames), list(e.regions)))
            if on_event:
                on_event(e)

        default_activations, default_steps = budgets(offices)
        ex = Explorer(body, max_activations=max_activations or default_activations,
                      max_steps=max_steps or default_steps, on_event=events)
        res = ex.run()
        seconds = time.perf_counter() - t0
        table = landmark_table(world, body.poses, writes)
        seen_again = landmark_table(world, body.poses, [(str(i), f, r) for i, (_, f, r) in enumerate(same)])
    finally:
        world.close()
    score = score_graph(res.graph, truth, table)
    score.update(activations=res.activations, steps=res.steps, seconds=round(seconds, 1), seed=seed,
                 offices=offices, start=start, stopped_by=res.stopped_by, untried=res.untried,
                 failed=res.failed, conflicts=res.conflicts, landmarks_written=len(res.memory),
                 landmark_places=table, cut=res.cut, merged=[list(m) for m in res.merged],
                 split=[list(m) for m in res.split], skipped=[list(m) for m in res.skipped])
    if res.uncut is not None:
        before = score_graph(res.uncut, truth, table) if res.cut else score     # nothing cut: the same graph
        score["before_cut"] = {k: before[k] for k in ("precision", "recall", "edges")}
    score["completed"] = res.completed
    score["same_keys"] = {"pictures": len(same),          # SAME_KEYS: how many, and how many truly that picture
                          "right": sum(table.get(name) is not None and seen_again.get(str(i)) == table[name]
                                       for i, (name, _, _) in enumerate(same))}
    if res.uncompleted is not None:
        before = score_graph(res.uncompleted, truth, table) if res.completed or res.pictures_merged else score
        score["before_completion"] = {k: before[k] for k in ("precision", "recall", "edges")}
    score["pictures_merged"] = [[keep, drop, round(cos, 3)] for keep, drop, cos in res.pictures_merged]
    score["offices_cut_off"] = cut_off_offices(res.graph)
    score["same_picture"] = res.graph.graph.get("same_picture", [])
    score["picture_past"] = picture_past_right(res.graph, truth, plan, score["match"], table)
    if res.unmerged is not None:
        before = score_graph(res.unmerged, truth, table) if res.unmerged is not res.graph else score
        score["before_picture_merge"] = {k: before[k] for k in ("precision", "recall", "edges")}
    score["_objects"] = {"graph": res.graph, "memory": res.memory, "plan": plan, "truth": truth,
                         "trajectory": [p[:2] for p in body.poses],
                         "marks": [(*body.poses[i][:2], str(n), ok) for i, n, ok in ends]}
    return score


def _print_event(e) -> None:
    if e.kind == "activation":
        u, b, v = e.triplet
        print(f"  {e.index:4d} {b:4s} {u} -> {v}  {e.steps} steps{'' if e.ok else '  (no result)'}"
              f"{'  ' + e.detail if e.detail else ''}", flush=True)
    elif e.kind == "start picture":
        print(f"  {e.index:4d} start office's picture {'found' if e.ok else 'not found'}, at {e.place or '?'} ({e.detail})",
              flush=True)
    elif e.kind in ("lost", "relocalised"):
        print(f"  {e.index:4d} {e.kind} {e.place or ''} {e.detail}", flush=True)
    elif e.kind == "wrote":
        print(f"  {e.index:4d} wrote {e.place}", flush=True)
    elif e.kind == "same keys":
        print(f"  {e.index:4d} not written: its keys are {e.place}'s", flush=True)
    elif e.kind == "keys disagree":
        print(f"  {e.index:4d} not {e.place}: {e.detail}", flush=True)
    elif e.kind == "left hall":
        print(f"  {e.index:4d} lost inside a hall: {'left it' if e.ok else 'still in it'} by cf", flush=True)
    elif e.kind == "surveyed":
        print(f"  {e.index:4d} hall mouth {e.place}: exits {e.detail}", flush=True)
    elif e.kind == "hall side":
        print(f"  {e.index:4d} picture passed on the {e.detail} ({e.place or 'unknown'}), then pd says hall: "
              "a hall's side wall, on into the hall", flush=True)
    elif e.kind == "kept apart":
        print(f"  {e.index:4d} {e.place} holds two offices' names on one side, kept apart ({e.detail})", flush=True)
    elif e.kind == "dropped door":
        print(f"  {e.index:4d} dropped {e.place}: its picture is a hall's (cf from {e.detail} to be tried again)",
              flush=True)
    elif e.kind == "dropped dead end":
        print(f"  {e.index:4d} dropped {e.place}: no io from it entered an office and no cf from it is left to try"
              f" (cf from {e.detail} to be tried again)", flush=True)
    elif e.kind == "compass":
        print(f"  {e.index:4d} not {e.place}: {e.detail} from where it passed before (written as new)", flush=True)
    elif e.kind == "dropped":
        u, b, v = e.triplet
        print(f"  {e.index:4d} dropped {b} {u} -> {v} (a plan failed over it; to be tried again)", flush=True)
    elif e.kind == "cut":
        print(f"  {e.index:4d} cut out {e.place}: no io from it entered an office (its cf in and out joined)",
              flush=True)
    elif e.kind == "merged":
        u, _, v = e.triplet
        print(f"  {e.index:4d} merged {v} into {u}: facing doors ({e.detail})", flush=True)
    elif e.kind == "skipped door":
        u, _, v = e.triplet
        print(f"  {e.index:4d} skipped door: cf {u} -> {v} (not -> {e.place}; {e.detail})", flush=True)
    elif e.kind == "misnamed hall":
        print(f"  {e.index:4d} new hall mouth {e.place}: its picture was taken for another's ({e.detail})", flush=True)
    elif e.kind == "picture merged":
        print(f"  {e.index:4d} merged {e.place} into {e.detail}", flush=True)
    elif e.kind == "dropped office":
        print(f"  {e.index:4d} dropped {e.place}: no edge joins it to the graph", flush=True)
    elif e.kind == "same picture":
        print(f"  {e.index:4d} {e.place} and {e.detail}: one picture, both names kept (one shares a door point)",
              flush=True)
    elif e.kind == "completed":
        print(f"  {e.index:4d} from the corridor's order: {e.detail}", flush=True)
    elif e.kind in ("split", "reordered"):
        u, _, v = e.triplet
        how = "split into" if e.kind == "split" else "put in door order:"
        print(f"  {e.index:4d} {how} {u} then {v}: doors close together ({e.detail})", flush=True)


def run(args: argparse.Namespace) -> int:
    from agent.graph import save_graph
    if args.offices < 1:
        raise BehavenavError(f"--offices must be a whole number >= 1, got {args.offices}")
    for flag in ("max_activations", "max_steps"):
        v = getattr(args, flag)
        if v is not None and v < 1:
            raise BehavenavError(f"--{flag.replace('_', '-')} must be >= 1, got {v}")
    for flag in ("graph_out", "memory_out", "png", "json", "trajectory_png"):   # fail now, not after minutes of exploring
        out = getattr(args, flag)
        if out:
            try:
                Path(out).parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise BehavenavError(f"cannot create the folder of --{flag.replace('_', '-')} {out}: "
                                     f"{exc.strerror or exc}") from None
    score = explore_building(args.seed, args.offices, args.start, max_activations=args.max_activations,
                             max_steps=args.max_steps, on_event=None if args.quiet else _print_event)
    objs = score.pop("_objects")
    pct = lambda v: "-" if v is None else f"{100 * v:.1f}%"
    print(f"explored seed {args.seed} ({args.offices} offices) from {args.start}: "
          f"{score['activations']} activations, {score['steps']} steps, {score['seconds']} s, "
          f"stopped: {score['stopped_by']}")
    print(f"edges: precision {pct(score['precision'])}, recall {pct(score['recall'])} "
          f"({score['edges']['correct']} right of {score['edges']['learned']} learned, "
          f"{score['edges']['truth']} in the building); places: {score['places']['matched']} of "
          f"{score['places']['truth']} found, {len(score['spurious_places'])} unmatched")
    for b, r in score["per_behavior"].items():
        print(f"  {b:4s} precision {pct(r['precision']):>6s}  recall {pct(r['recall']):>6s}  "
              f"({r['correct']}/{r['learned']} learned, {r['truth']} true)")
    if score["same_keys"]["pictures"]:
        print(f"pictures named by their keys instead of written anew: {score['same_keys']['pictures']} "
              f"({score['same_keys']['right']} truly that picture)")
    if score["picture_past"]["learned"]:
        print(f"where office pictures hang (past or before their doors), learned at door points: "
              f"{score['picture_past']['learned']} ({score['picture_past']['right']} as the building has them)")
    if score["untried"]:
        print(f"not reached within the budget: {len(score['untried'])} (place, behavior) pairs")
    if score["offices_cut_off"]:
        print(f"learned offices that no plan joins both ways to the most offices: {', '.join(score['offices_cut_off'])}")
    if args.graph_out:
        save_graph(objs["graph"], args.graph_out)
        if not str(args.graph_out).lower().endswith(".json"):
            print(f"graph: {args.graph_out} holds the triplets only; missions on it need what a .json graph "
                  f"keeps too (doors, pictures, where they hang, names of one picture)")
    if args.memory_out:
        objs["memory"].save(args.memory_out)
    if args.png:
        from sim.graph_diff_png import save_graph_diff_png
        save_graph_diff_png(objs["plan"], objs["truth"], score, args.png)
        print(f"differences: {args.png}")
    if args.trajectory_png:
        from sim.map_png import save_map_png
        save_map_png(objs["plan"], args.trajectory_png, trajectory=objs["trajectory"], marks=objs["marks"],
                     title=f"exploration of seed {args.seed}: {score['activations']} activations, "
                           f"{score['steps']} steps (numbers: where each tried behavior ended)")
        print(f"trajectory: {args.trajectory_png}")
    if args.json:
        from agent.reports import write_json_report
        write_json_report(args.json, score, default=str)
    return 0

