"""Which door the first cf after an oo would stop at, from the floor plans alone (no rendering).

An oo settles about ``--past`` m beyond its door (the executor's CF_START_AHEAD_M) and a side picture
passes in view only from about ``--view`` m ahead, so pictures between stay unseen.  For every office
of the given buildings and both ways out, the robot stands ``--past`` m beyond the door, backs each
``--back`` distance, and the first office picture more than ``--view`` m ahead is the place its cf
stops at; compared with the ground truth's next place on that corridor (explore.BACK_AFTER_OO_M):

    python benchmarks/oo_dead_zone.py --back 0 1.0 1.5 2.0
"""
from __future__ import annotations

import argparse
from collections import Counter

from agent.executor import cf_chain
from agent.ground_truth import behavioral_graph
from sim.floorplan import generate
from sim.splits import building_seed


def first_stops(plan, past: float, back: float, view: float) -> dict[tuple[str, str], str]:
    """How the first cf after each oo of ``plan`` ends, by (office, corridor direction): "right",
    "skips to a farther door", "skips to the corridor's end", "stops at a door of the start's stop"
    or "stops at a door behind"; oo whose next place is not a door are left out."""
    truth = behavioral_graph(plan)
    pictures = {lm.place: lm for lm in plan.landmarks}
    corridors = {c.id: c for c in plan.corridors}
    out: dict[tuple[str, str], str] = {}
    for office in plan.offices:
        c = corridors[office.door.corridor]
        for sign, direction in ((1, "r"), (-1, "l")):
            entrance = next(v for _, v, b in truth.out_edges(office.id, data="behavior")
                            if b in ("ool", "oor") and truth.nodes[v]["direction"] == direction)
            chain = cf_chain(truth, entrance)
            if not chain or not truth.nodes[chain[0]].get("doors"):
                continue
            robot = office.door.s + sign * (past - back)
            ahead = []
            for other in plan.offices:
                if other is office or other.door.corridor != c.id:
                    continue
                lm = pictures[other.id]
                rel = ((lm.x if c.axis == "x" else lm.y) - robot) * sign
                if rel > view:
                    ahead.append((rel, other.id))
            seen = min(ahead)[1] if ahead else None
            if seen is None:
                how = "skips to the corridor's end"
            elif seen in truth.nodes[chain[0]]["doors"]:
                how = "right"
            elif seen in truth.nodes[entrance].get("doors", []):
                how = "stops at a door of the start's stop"
            elif any(seen in truth.nodes[n].get("doors", []) for n in chain):
                how = "skips to a farther door"
            else:
                how = "stops at a door behind"
            out[(office.id, direction)] = how
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--back", type=float, nargs="+", default=[0.0, 1.5], help="metres backed before the cf")
    ap.add_argument("--past", type=float, default=1.4, help="metres past its door where an oo settles")
    ap.add_argument("--view", type=float, default=1.45, help="a side picture passes in view from this far ahead")
    ap.add_argument("--offices", type=int, default=8)
    ap.add_argument("--eval", type=int, default=20, help="eval buildings (from the first)")
    ap.add_argument("--val", type=int, default=6, help="val buildings (from the first)")
    args = ap.parse_args(argv)
    if args.offices < 1 or args.eval < 0 or args.val < 0 or args.eval + args.val < 1 or min(args.back) < 0:
        ap.error(f"need --offices >= 1, --eval and --val >= 0 with at least one building, --back >= 0 "
                 f"(got --offices {args.offices}, --eval {args.eval}, --val {args.val}, --back {args.back})")
    seeds = [building_seed("eval", i) for i in range(args.eval)] + [building_seed("val", i) for i in range(args.val)]
    plans = [generate(s, args.offices) for s in seeds]
    print(f"{len(plans)} buildings, oo settles {args.past} m past its door, pictures seen from {args.view} m ahead")
    for back in args.back:
        total = Counter(how for plan in plans for how in first_stops(plan, args.past, back, args.view).values())
        print(f"back {back:.1f} m: of {sum(total.values())} oo whose next place is a door: "
              + ", ".join(f"{k} {v}" for k, v in sorted(total.items())))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
