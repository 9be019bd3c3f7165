"""Exploration on unseen buildings: how much of each behavioral graph the robot learns by itself.

    python benchmarks/explore_buildings.py --buildings 20 --offices 8 [--missions 5] [--json out.json]

For each eval building (``sim.splits.building_seed("eval", i)``; ``--split val`` for tuning): explore from O1 with the learned
behaviors and perception (:func:`agent.cli_explore.explore_building`), then print edge precision and
recall against the ground truth, activations, simulated control steps and wall time.  With
``--missions K``: K missions between random offices (same start poses for both) run with the vision
executor on the learned graph + the memory exploration wrote, and on the ground-truth graph + a
guided-tour memory; success is the true place at the end (the office the robot really stands in).
The summary's ``cf_by_picture_gap`` counts the cf edges between successive office entrances found
and true, by how far apart their doors' pictures hang (:func:`cf_by_picture_gap`).  Its
``before_cut`` scores the same explorations before door points without an office were cut out of
the graphs (``agent.explore.CUT_DOORLESS``; the robot's path does not depend on it), and its
``before_completion`` before the graphs were completed from each corridor's order of doors
(``agent.corridor_order``, after the cut; the path does not depend on it either), and its
``before_picture_merge`` before pictures written twice were merged (``agent.picture_merge``, last;
with how many were merged and how many of those truly showed one picture).  Its ``same_keys``
counts the pictures not written anew because their keys agreed with a written picture's
(``agent.explore.SAME_KEYS``) and how many of them really showed that picture.  Its ``picture_past``
counts the door points' pictures whose place past or before their door exploration learned
(``agent.explore.PICTURE_PAST``) and how many of those say what the building has.
One core (torch threads 1); this takes minutes per building.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def learned_offices(score: dict) -> dict[str, str]:
    """Ground-truth office -> the first learned office node the scorer matched to it."""
    learned, inverse = score["_objects"]["graph"], {}
    for node, gt in score["match"].items():
        if learned.nodes[node].get("kind") == "office":
            inverse.setdefault(gt, node)
    return inverse


def _missions(score: dict, k: int, seed: int) -> dict:
    """K missions on the learned graph and on the ground truth, from the same true start poses."""
    import numpy as np
    from agent.errors import BehavenavError
    from agent.missions import build_memory, run_mission
    from sim.locate import office_start_pose, true_place
    from sim.world import World
    objs = score["_objects"]
    plan, truth, learned, memory = objs["plan"], objs["truth"], objs["graph"], objs["memory"]
    inverse = learned_offices(score)
    offices = [o.id for o in plan.offices]
    rng = np.random.default_rng([seed, 0xE7])
    out = {"learned": 0, "truth": 0, "missions": k, "unplannable_on_learned": 0}
    world = World(plan)
    try:
        tour = build_memory(world, truth)
        for m in range(k):
            a, b = rng.choice(offices, size=2, replace=False)
            pose = office_start_pose(plan, str(a), seed * 1000 + m)
            r = run_mission(world, truth, str(b), start_place=str(a), memory=tour, start_pose=pose)
            out["truth"] += int(r.success)
            if str(a) in inverse and str(b) in inverse:
                try:
                    run_mission(world, learned, inverse[str(b)], start_place=inverse[str(a)], memory=memory,
                                start_pose=pose)
                    out["learned"] += int(true_place(plan, truth, world.pose()) == str(b))
                except BehavenavError:
                    out["unplannable_on_learned"] += 1
            else:
                out["unplannable_on_learned"] += 1
    finally:
        world.close()
    return out


def true_cf_pairs(score: dict, key: str) -> int:
    """How many of the (u, v) pairs of learned places under ``score[key]`` stand for two ground-truth
    places joined by a cf that way: ``split``, the door points put in door order (first, second);
    ``skipped``, the cf made to end at a door passed unseen (SKIPPED_DOOR)."""
    truth, match = score["_objects"]["truth"], score["match"]
    ok = 0
    for a, b in score.get(key, []):
        u, v = match.get(a), match.get(b)
        ok += bool(u and v and truth.has_edge(u, v) and truth.edges[u, v]["behavior"] == "cf")
    return ok


def one_place(score: dict, pairs: list) -> int:
    """How many pairs of written names (their first two items) the simulator saw one place's picture in."""
    place = score["landmark_places"].get
    return sum(place(p[0]) is not None and place(p[0]) == place(p[1]) for p in pairs)


GAP_CLASSES = ("inverted", "under 0.7 m", "under 1.5 m", "1.5 m or more")


def cf_by_picture_gap(plan, truth, missing_edges: list[str]) -> dict[str, list[int]]:
    """The ground truth's cf edges from one office entrance to the next, by how far apart along the
    travel their doors' pictures hang (a picture hangs 0.85 m before or past its door, so two doors on
    opposite walls 1 m apart can show their pictures in the other order: "inverted"); each class gives
    [found, true].  Exploration orders door points by pictures, the ground truth by doors."""
    axis = {c.id: c.axis for c in plan.corridors}
    where = {lm.place: (lm.x, lm.y) for lm in plan.landmarks}
    missing = {tuple(t.split()) for t in missing_edges}
    out = {k: [0, 0] for k in GAP_CLASSES}
    for u, v, b in truth.edges(data="behavior"):
        a, c = truth.nodes[u], truth.nodes[v]
        if b != "cf" or "doors" not in a or "doors" not in c:
            continue
        i, sign = (0 if axis[a["corridor"]] == "x" else 1), (1 if a["direction"] == "r" else -1)
        gap = min(sign * where[o][i] for o in c["doors"]) - max(sign * where[o][i] for o in a["doors"])
        k = GAP_CLASSES[0 if gap < 0 else 1 if gap < 0.7 else 2 if gap < 1.5 else 3]
        out[k][1] += 1
        out[k][0] += (u, b, v) not in missing
    return out


def _pooled(scores: list[dict]) -> tuple[float | None, float | None]:
    """Edge precision and recall over several buildings' scores (each with ``edges`` and ``recall``)."""
    learned = sum(r["edges"]["learned"] for r in scores)
    correct = sum(r["edges"]["correct"] for r in scores)
    true = sum(r["edges"]["truth"] for r in scores)
    covered = sum(round((r["recall"] or 0) * r["edges"]["truth"]) for r in scores)
    return (round(correct / learned, 4) if learned else None), (round(covered / true, 4) if true else None)


def main(argv=None) -> int:
    import torch
    from tqdm import tqdm
    from agent.cli_explore import explore_building
    from sim.splits import building_seed
    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--buildings", type=int, default=20)
    ap.add_argument("--first", type=int, default=0, help="index of the first building of the split")
    ap.add_argument("--split", choices=("eval", "val"), default="eval",
                    help="eval buildings (default, the reported figures) or val (for tuning)")
    ap.add_argument("--offices", type=int, default=8)
    ap.add_argument("--missions", type=int, default=0, help="missions per building on each graph (0: none)")
    ap.add_argument("--max-activations", type=int, default=None)
    ap.add_argument("--max-steps", type=int, default=None)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.buildings < 1 or args.offices < 1 or args.first < 0 or args.missions < 0:
        ap.error(f"--buildings and --offices must be >= 1, --first and --missions >= 0 (got --buildings "
                 f"{args.buildings}, --offices {args.offices}, --first {args.first}, --missions {args.missions})")
    rows = []
    t0 = time.perf_counter()
    for i in tqdm(range(args.first, args.first + args.buildings), desc="explore", unit="building", file=sys.stderr):
        seed = building_seed(args.split, i)
        s = explore_building(seed, args.offices, max_activations=args.max_activations, max_steps=args.max_steps)
        row = {k: s[k] for k in ("seed", "precision", "recall", "activations", "steps", "seconds", "stopped_by")}
        row.update(edges=s["edges"], untried=len(s["untried"]), failed=len(s["failed"]),
                   missing_places=len(s["missing_places"]), spurious_places=len(s["spurious_places"]),
                   per_behavior=s["per_behavior"], cut=s.get("cut", []), before_cut=s.get("before_cut"),
                   completed=s.get("completed", []), before_completion=s.get("before_completion"),
                   same_keys=s.get("same_keys", {"pictures": 0, "right": 0}),
                   pictures_merged=s.get("pictures_merged", []), before_picture_merge=s.get("before_picture_merge"),
                   offices_cut_off=len(s.get("offices_cut_off", [])),
                   pictures_merged_right=one_place(s, s.get("pictures_merged", [])),
                   same_picture=s.get("same_picture", []), same_picture_right=one_place(s, s.get("same_picture", [])),
                   picture_past=s.get("picture_past", {"learned": 0, "right": 0}),
                   merged=len(s.get("merged", [])), split=len(s.get("split", [])), split_right=true_cf_pairs(s, "split"),
                   skipped=len(s.get("skipped", [])), skipped_right=true_cf_pairs(s, "skipped"),
                   cf_by_picture_gap=cf_by_picture_gap(s["_objects"]["plan"], s["_objects"]["truth"],
                                                       s["missing_edges"]))
        if args.missions:
            row["missions"] = _missions(s, args.missions, seed)
        rows.append(row)
        print(f"seed {seed}: precision {row['precision']}, recall {row['recall']}, {row['activations']} "
              f"activations, {row['steps']} steps, {row['seconds']} s, stopped: {row['stopped_by']}"
              + (f", missions learned {row['missions']['learned']}/{args.missions} truth "
                 f"{row['missions']['truth']}/{args.missions}" if args.missions else ""), flush=True)
    precision, recall = _pooled(rows)
    summary = {
        "buildings": len(rows), "split": args.split, "offices": args.offices,
        "precision": precision, "recall": recall,
        "mean_activations": round(statistics.mean(r["activations"] for r in rows), 1),
        "mean_steps": round(statistics.mean(r["steps"] for r in rows), 1),
        "mean_seconds": round(statistics.mean(r["seconds"] for r in rows), 1),
        "seconds": round(time.perf_counter() - t0, 1),
    }
    per: dict[str, list[int]] = {}                     # behavior -> [learned, correct, truth, covered]
    for r in rows:
        for b, v in r["per_behavior"].items():
            acc = per.setdefault(b, [0, 0, 0, 0])
            acc[0] += v["learned"]; acc[1] += v["correct"]; acc[2] += v["truth"]
            acc[3] += round((v["recall"] or 0) * v["truth"])
    summary["per_behavior"] = {b: {"precision": round(c / n, 3) if n else None,
                                   "recall": round(k / t, 3) if t else None}
                               for b, (n, c, t, k) in sorted(per.items())}
    summary["cf_by_picture_gap"] = {k: [sum(r["cf_by_picture_gap"][k][j] for r in rows) for j in (0, 1)]
                                    for k in GAP_CLASSES}        # [found, true] (see cf_by_picture_gap)
    summary["stopped_by"] = dict(Counter(r["stopped_by"] for r in rows))
    summary["door_points_merged"] = sum(r["merged"] for r in rows)      # facing doors made one (MERGE_FACING)
    summary["door_points_split"] = sum(r["split"] for r in rows)        # close doors put in door order (SPLIT_FACING)
    summary["splits_right"] = sum(r["split_right"] for r in rows)       # ... of them a true pair in the true order
    summary["skipped_doors"] = sum(r["skipped"] for r in rows)          # cf made to end at a door it passed unseen
    summary["skipped_right"] = sum(r["skipped_right"] for r in rows)    # ... of them a ground-truth cf edge
    summary["offices_cut_off"] = sum(r["offices_cut_off"] for r in rows)  # learned offices outside the largest two-way part
    summary["same_keys"] = {k: sum(r["same_keys"][k] for r in rows)    # pictures named by their keys
                            for k in ("pictures", "right")}             # (SAME_KEYS), and truly that one
    if all(r["before_cut"] for r in rows):          # the same exploration without cutting door points out
        precision, recall = _pooled([r["before_cut"] for r in rows])
        summary["before_cut"] = {"precision": precision, "recall": recall,
                                 "doors_cut": sum(len(r["cut"]) for r in rows)}
    if all(r["before_completion"] for r in rows):   # the same explorations before agent.corridor_order
        precision, recall = _pooled([r["before_completion"] for r in rows])
        summary["before_completion"] = {"precision": precision, "recall": recall,
                                        "changes": sum(len(r["completed"]) for r in rows)}
    if all(r["before_picture_merge"] for r in rows):   # ... and before agent.picture_merge
        precision, recall = _pooled([r["before_picture_merge"] for r in rows])
        summary["before_picture_merge"] = {"precision": precision, "recall": recall,
                                           "pictures_merged": sum(len(r["pictures_merged"]) for r in rows),
                                           "merged_right": sum(r["pictures_merged_right"] for r in rows)}
    summary["same_picture"] = {"pairs": sum(len(r["same_picture"]) for r in rows),
                               "right": sum(r["same_picture_right"] for r in rows)}
    summary["picture_past"] = {k: sum(r["picture_past"][k] for r in rows) for k in ("learned", "right")}
    if args.missions:
        summary["missions_learned"] = sum(r["missions"]["learned"] for r in rows)
        summary["missions_truth"] = sum(r["missions"]["truth"] for r in rows)
        summary["missions"] = args.missions * len(rows)
    print(json.dumps(summary))
    if args.json:
        Path(args.json).write_text(json.dumps({"summary": summary, "buildings": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
