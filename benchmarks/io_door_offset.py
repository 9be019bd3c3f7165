"""Can the explorer measure where a door is from its own odometry?  Explore buildings and, for each
io activation, compare how far the robot drove along its heading before the commanded turn passed
``agent.explore.IO_TURN_DEG`` (own commands only) with where the entered office's door and picture
truly were; and judge each facing-door merge (``Explorer._merge_facing``) by the true doors.

    python benchmarks/io_door_offset.py --seed 500004 [--seed 500005 ...] [--offices 8]

Why: exploration makes its door points from pictures, the ground truth from doors (one decision
point for doors within 0.75 m, ``agent.ground_truth.MERGE_DISTANCE``), and a picture hangs 0.85 m
before or past its door.  So a facing pair whose pictures hang on opposite sides becomes two learned
points joined by a wrong cf (val 500001: ``EO1r cf EO1r``, used by 8 of its 14 plans, see
``explore_beliefs.py --seed 500001 --plans``), and a staggered pair whose pictures leave the view
together becomes one.  Telling them apart needs each
door's position, which pictures alone do not give.  Session 18, val 500001 and 500004 (42 io that entered): where the
forward travel was over 0.4 m, the door was 0.43 m further on (0.38-0.50, 24 io); under 0.4 m, 0.13 m
(18 io: the door was beside the robot).  Which of the two it was says on which side of its door the
picture hangs.  The one facing-door candidate (500001, O3 and O1, truly 0.00 m apart) came out
-0.24 m apart by odometry and was merged.  Where the robot stands when it starts an io, relative to
the picture, varies by about 1 m (the "picture" column), which limits how well two doors' positions
compare when they were measured on different visits.
Also each learned facing point (one door point with an office on each side, ``Explorer._facing``):
its two doors' odometry gap against the true one.  Session 23, val 500000-500005 (``--seed 500000
--seed 500001 --seed 500002``, and 500003-500005): 9 such points, 6 of them two decision points in the
ground truth; of the 6 with both doors measured, the 0.75 m rule on odometry decided 5 as the ground
truth does (O7/O8 truly 1.00 m apart: 0.98 and 1.21 m; O6/O7 2.00: 1.90; O3/O6 0.00: 0.03 and 0.48;
wrong: O5/O3 0.50: 1.60).
One core; minutes per building.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def along(pose, x: float, y: float) -> float:
    """Metres of (x, y) ahead of ``pose`` along its heading."""
    return (x - pose[0]) * math.cos(pose[2]) + (y - pose[1]) * math.sin(pose[2])


def explore(seed: int, offices: int) -> tuple[list[dict], list[dict], list[dict]]:
    import torch
    from agent import explore as E
    from agent.cli_explore import _PoseLog, budgets, landmark_table
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.locate import office_start_pose
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(seed, offices)
    world = World(plan)
    rows: list[dict] = []
    try:
        world.reset_robot(*office_start_pose(plan, "O1", 0))
        log = _PoseLog(SimBody(world), world)
        writes = []

        def on_event(e):
            if e.kind == "wrote":
                writes.append((e.place, list(e.frames), list(e.regions)))

        a, s = budgets(offices)
        ex = E.Explorer(log, max_activations=a, max_steps=s, on_event=on_event)
        execute = ex._execute

        def traced(here, behavior, target, kind, body=None):
            if behavior not in ("iol", "ior"):
                return execute(here, behavior, target, kind, body)
            pose = log.poses[-1]
            odo = E.TurnOdometer(body or log)
            ok = execute(here, behavior, target, kind, odo)
            x, y, _ = log.poses[-1]
            region = plan.region_at(x, y)
            if region >= 2:
                office = plan.offices[region - 2]
                pic = next((lm for lm in plan.landmarks if lm.place == office.id), None)
                rows.append({"seed": seed, "behavior": behavior, "ok": ok, "office": office.id,
                             "odo": odo.forward, "door": along(pose, office.door.x, office.door.y),
                             "picture": None if pic is None else along(pose, pic.x, pic.y)})
            return ok

        ex._execute = traced
        merge, pairs = ex._merge_facing, []

        def judged():                          # each facing-door candidate with both doors measured
            for a, metres, b in ex.cf_runs:
                if a in ex.door_m and b in ex.door_m:
                    pairs.append({"a": a, "b": b, "gap": ex.door_gap(a, metres, b)})
            merge()

        ex._merge_facing = judged
        ex.run()
        table = landmark_table(world, log.poses, writes)
    finally:
        world.close()
    doors = {o.id: o.door for o in plan.offices}

    def true_gap(oa: str | None, ob: str | None) -> float | None:
        """Metres between two offices' doors along their corridor (None: not both on one corridor)."""
        known = oa in doors and ob in doors and doors[oa].corridor == doors[ob].corridor
        return abs(doors[oa].s - doors[ob].s) if known else None

    for p in pairs:
        oa, ob = table.get(p["a"][0]), table.get(p["b"][0])
        if (true := true_gap(oa, ob)) is not None:
            p["true_gap"] = true
        p["offices"] = (oa, ob)
    facing = []
    for node, attrs in ex.rec.graph.nodes(data=True):   # learned points with a door on each side
        sides = attrs.get("doors") or {}
        if attrs.get("kind") != "point" or sorted(sides.values()) != ["left", "right"]:
            continue
        (ka, sa), (kb, sb) = sorted(sides.items(), key=lambda kv: kv[1])
        oa, ob = table.get(ka), table.get(kb)
        measured = (ka, sa) in ex.door_m and (kb, sb) in ex.door_m
        gap = ex.door_m[(kb, sb)] - ex.door_m[(ka, sa)] if measured else None
        facing.append({"node": node, "gap": gap, "true_gap": true_gap(oa, ob), "offices": (oa, ob)})
    return rows, pairs, facing


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, action="append", required=True,
                    help="building seed, repeatable (eval 1000000+, val 500000+)")
    ap.add_argument("--offices", type=int, default=8)
    args = ap.parse_args(argv)
    if args.offices < 1:
        ap.error(f"--offices must be >= 1, got {args.offices}")
    rows, pairs, facing = [], [], []
    print("seed     io   ok  office  odo m  door m  picture m  picture hangs")
    for seed in args.seed:
        ios, cands, points = explore(seed, args.offices)
        pairs += [dict(p, seed=seed) for p in cands]
        facing += [dict(p, seed=seed) for p in points]
        for r in ios:
            rows.append(r)
            hangs = "?" if r["picture"] is None else ("before" if r["picture"] < r["door"] else "past")
            pic = "   -" if r["picture"] is None else f"{r['picture']:6.2f}"
            print(f"{r['seed']}  {r['behavior']}  {'yes' if r['ok'] else 'no ':3s}  {r['office']:6s} "
                  f"{r['odo']:5.2f}  {r['door']:6.2f}  {pic}     {hangs}", flush=True)
    print("\nfacing-door candidates (a cf between door points on opposite sides, both doors measured):")
    from agent.ground_truth import MERGE_DISTANCE
    right = 0
    for p in pairs:
        true = p.get("true_gap")
        merge = abs(p["gap"]) < MERGE_DISTANCE
        ok = true is not None and merge == (true < MERGE_DISTANCE)
        right += ok
        print(f"{p['seed']}  {p['a'][0]}/{p['b'][0]} = {p['offices'][0]}/{p['offices'][1]}: odometry {p['gap']:+.2f} m "
              f"({'merge' if merge else 'keep'}), truly {'?' if true is None else f'{true:.2f} m'}"
              f"{'' if ok else '  WRONG'}")
    print(f"{right} of {len(pairs)} candidates decided as the ground truth's {MERGE_DISTANCE} m rule does")
    print("\nlearned facing points (one door point, an office on each side; odometry: the right door's "
          "metres past its picture minus the left door's):")
    split_right = measured = 0
    for p in facing:
        true, gap = p["true_gap"], p["gap"]
        verdict = ""
        if gap is not None and true is not None:
            measured += 1
            ok = (abs(gap) >= MERGE_DISTANCE) == (true >= MERGE_DISTANCE)
            split_right += ok
            verdict = "" if ok else "  WRONG"
        odo = "?" if gap is None else f"{gap:+.2f} m ({'split' if abs(gap) >= MERGE_DISTANCE else 'one point'})"
        print(f"{p['seed']}  {p['node']} = {p['offices'][0]}/{p['offices'][1]}: odometry {odo}, truly "
              f"{'?' if true is None else f'{true:.2f} m'}{verdict}")
    two = sum(p["true_gap"] is not None and p["true_gap"] >= MERGE_DISTANCE for p in facing)
    print(f"{len(facing)} learned facing points, {two} of them two decision points in the ground truth; "
          f"of the {measured} with both doors measured, "
          f"{split_right} decided as the ground truth's {MERGE_DISTANCE} m rule does")
    if not rows:
        print("no io entered an office")
        return 0
    for lo, hi in ((-9.0, 0.4), (0.4, 9.0)):
        sel = [r for r in rows if lo <= r["odo"] < hi]
        if sel:
            err = [r["door"] - r["odo"] for r in sel]
            print(f"odo {lo:+.1f}..{hi:+.1f} m: {len(sel)} io, door - odo mean {sum(err) / len(err):.2f} m "
                  f"(min {min(err):.2f}, max {max(err):.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
