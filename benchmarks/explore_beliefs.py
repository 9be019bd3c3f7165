"""Why exploration records wrong edges: explore buildings and sort every recorded activation by
where the simulator says the robot really was when it started and when it ended.

    python benchmarks/explore_beliefs.py --seed 500000 [--seed 500001 ...] [--offices 8] [--show CAUSE] [--plans]

For each activation that recorded a triplet ``<u | b | v>`` (in the ground truth's names through the
scorer's node match, and the explorer's final names for merged places):

* ``right``: the triplet is a ground-truth edge;
* ``start belief wrong``: the robot was not at ``u`` when it started (it believed it was: after a
  relocalisation, a plan that "succeeded" elsewhere, or an earlier misnamed end);
* ``end misnamed``: it started at ``u`` but named the place it ended at wrong (``motion right``: the
  true end is ``b``'s ground-truth successor of ``u``);
* ``motion wrong``: start and end named truly, but ``b`` took it somewhere the ground truth's ``b``
  does not lead (a door skipped, a ch into the wrong exit);
* ``unmatched``: ``u`` or ``v`` matches no ground-truth place.

Also how often relocalisations and plans the executor called successful put the robot where it
believed, and relocalisations by what made the robot lost (session 23, val 500000-500005: after a
dead end 24 of 29 right, after a ch or cc 5 of 11, after an io 8 of 9, on the way to a place 23 of
26, with no known way 14 of 16).  Val 500000-500002 (session 13): of 179 recorded activations 120
right, 34 from a wrong start belief, 16 with the end misnamed, 6 with the motion wrong, 3 unmatched;
relocalisations put the robot where it believed 26 times of 49, plans the executor called successful
18 of 26.  Session 15 (500000-500003): of 264, 174 right, 56 from a wrong start belief, 26 with the
end misnamed, 4 motion wrong, 4 unmatched; relocalisations that ended at a door right 29 times of 46,
in a hall 3 of 17.
One core; minutes per building.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def is_truth(truth_edges: set, u: str | None, b: str, v: str | None) -> bool:
    """``<u | b | v>`` is a ground-truth edge; ch and cc are recorded as ch + cf, so their pair is compared."""
    if b[:2] in ("ch", "cc"):
        succ = {(x, c): y for x, c, y in truth_edges}
        return succ.get((succ.get((u, b)), "cf")) == v
    return (u, b, v) in truth_edges


def classify(truth_edges: set, match: dict, triplet: tuple, start: str | None, end: str | None) -> str:
    """The cause of one recorded triplet (module docstring); ``start`` / ``end``: true places."""
    u, b, v = triplet
    if u not in match or v not in match:
        return "unmatched"
    U, V = match[u], match[v]
    right, motion = is_truth(truth_edges, U, b, V), is_truth(truth_edges, start, b, end)
    if right:
        return "right"
    if U != start:
        return "start belief wrong"
    if V != end:
        return "end misnamed (motion right)" if motion else "end misnamed (motion wrong too)"
    return "motion wrong"


def lost_cause(detail: str, last) -> str:
    """What made the robot lost, from the "lost" event's ``detail`` and the last activation event:
    "after a dead end" (a cf that met one), "after ch/cc", "after io", "after oo", "after cf",
    "on the way" (a plan failed) or "with no known way" (a walk)."""
    if detail.startswith("on the way"):
        return "on the way"
    if detail.startswith("no known way"):
        return "with no known way"
    b = detail.removeprefix("after ").strip()
    if b == "cf" and last is not None and "dead end" in (last.detail or ""):
        return "after a dead end"
    return "after " + ({"ch": "ch/cc", "cc": "ch/cc", "io": "io", "oo": "oo"}.get(b[:2], b))


def explore(seed: int, offices: int):
    """One building: the explorer, its result, the ground truth, and each event with the true place."""
    import torch
    from agent.cli_explore import _PoseLog, budgets, landmark_table
    from agent.explore import Explorer
    from agent.ground_truth import behavioral_graph
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.locate import office_start_pose, true_place
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(seed, offices)
    truth = behavioral_graph(plan)
    world = World(plan)
    try:
        world.reset_robot(*office_start_pose(plan, "O1", 0))
        body = _PoseLog(SimBody(world), world)
        events, writes = [], []

        def on_event(e):
            events.append((e, true_place(plan, truth, body.poses[-1])))
            if e.kind == "wrote":
                writes.append((e.place, list(e.frames), list(e.regions)))

        activations, steps = budgets(offices)
        ex = Explorer(body, max_activations=activations, max_steps=steps, on_event=on_event)
        navigate, plans = ex._navigate, []

        def traced(here, plan_):                  # each plan run: (plan, start belief, end, true start, true end)
            start = true_place(plan, truth, body.poses[-1])
            at = navigate(here, plan_)
            plans.append((list(plan_), here, at, start, true_place(plan, truth, body.poses[-1]), ex.activations))
            return at

        ex._navigate = traced
        res = ex.run()
        ex.plans = plans
        table = landmark_table(world, body.poses, writes)
    finally:
        world.close()
    return ex, res, truth, table, events


def print_plans(seed: int, ex, edges: set, match: dict) -> None:
    """Each plan the explorer ran, in ground-truth names (the final node match): RIGHT (it truly ended
    at the plan's goal), WRONG (the executor called it successful elsewhere) or FAIL; an edge marked
    (X) is not in the ground truth.  Shows how one wrong edge misleads many plans."""
    wrong_edges: Counter = Counter()
    for plan, here, at, start, end, index in ex.plans:
        def name(n):
            return match.get(ex.rec.resolve(n), "?")
        marks = []
        for u, b, v in plan:
            U, V = name(u), name(v)
            ok = (U, b, V) in edges or is_truth(edges, U, b, V)      # a plan's ch runs to a corridor start
            marks.append(f"{U} {b} {V}" + ("" if ok else " (X)"))
            if not ok:
                wrong_edges[(U, b, V)] += 1
        status = "FAIL" if at is None else ("RIGHT" if end == name(plan[-1][2]) else "WRONG")
        print(f"{seed} #{index} {status}: believed at {name(here)}, truly {start}; ended truly at {end}; "
              f"plan {', '.join(marks)}")
    for (u, b, v), n in wrong_edges.most_common(3):
        print(f"{seed}: wrong edge {u} {b} {v} in {n} of {len(ex.plans)} plans")


def main(argv=None) -> int:
    from agent.graph_score import score_graph
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, action="append", required=True,
                    help="building seed, repeatable (eval 1000000+, val 500000+)")
    ap.add_argument("--offices", type=int, default=8)
    ap.add_argument("--plans", action="store_true",
                    help="also print every plan the explorer ran, its edges marked against the ground truth")
    ap.add_argument("--show", default=None, metavar="CAUSE",
                    help="print the activations of causes starting with this (e.g. 'start')")
    args = ap.parse_args(argv)
    if args.offices < 1:
        ap.error(f"--offices must be >= 1, got {args.offices}")
    causes: Counter = Counter()
    by_behavior: dict[str, Counter] = defaultdict(Counter)
    where: Counter = Counter()
    lost_by: Counter = Counter()                   # (what made the robot lost, relocalised right)
    for seed in args.seed:
        ex, res, truth, table, events = explore(seed, args.offices)
        score = score_graph(res.graph, truth, table)
        match = score["match"]
        edges = {(u, b, v) for u, v, b in truth.edges(data="behavior")}
        before, last, why = "O1", None, "?"
        for e, now in events:
            if e.kind == "lost":
                why = lost_cause(e.detail, last)
            if e.kind in ("navigate", "relocalised"):
                if e.place is not None:
                    ok = match.get(ex.rec.resolve(e.place)) == now
                    kind = f"relocalised ({e.detail})" if e.kind == "relocalised" else "plan called successful"
                    where[(kind, ok)] += 1
                    if e.kind == "relocalised":
                        lost_by[(why, ok)] += 1
                before = now
            elif e.kind == "activation":
                last = e
                u, b, v = e.triplet
                start, before = before, now
                if v == "?":
                    continue
                t = (ex.rec.resolve(u), b, ex.rec.resolve(v))
                cause = classify(edges, match, t, start, now)
                causes[cause] += 1
                by_behavior[b][cause] += 1
                if args.show and cause.startswith(args.show):
                    print(f"{seed} #{e.index} {cause}: {t[0]} {b} {t[2]} = {match.get(t[0], '?')} {b} "
                          f"{match.get(t[2], '?')}; truly {start} -> {now}")
        if args.plans:
            uncut = res.uncut if res.uncut is not None else res.graph    # plans ran before the cut
            print_plans(seed, ex, edges, score_graph(uncut, truth, table)["match"])
        print(f"seed {seed}: precision {score['precision']}, recall {score['recall']}, "
              f"{res.activations} activations, stopped: {res.stopped_by}", flush=True)
    total = sum(causes.values())
    print(f"\n{total} recorded activations:")
    for cause, n in causes.most_common():
        per = ", ".join(f"{b} {c[cause]}" for b, c in sorted(by_behavior.items()) if c[cause])
        print(f"  {n:4d} {cause:32s} ({per})")
    for kind in sorted({k for k, _ in where}):
        right, wrong = where[(kind, True)], where[(kind, False)]
        if right + wrong:
            print(f"{kind}: at the place believed {right} of {right + wrong}")
    for why in sorted({k for k, _ in lost_by}):
        right, wrong = lost_by[(why, True)], lost_by[(why, False)]
        print(f"relocalised, lost {why}: at the place believed {right} of {right + wrong}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
