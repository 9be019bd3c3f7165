"""How often exploration names a picture wrong: explore one building and check every naming of a
sighting (``Explorer._name_of``: a known memory place or a newly written one) against the landmark
that the simulator's segmentation shows under the sighting's image regions.

    python benchmarks/explore_naming.py --seed 1000006 [--offices 8] [--all]

Prints each wrong naming (with its votes), then the count of right and wrong namings per kind
(known / new) and side, and the graph's edge precision and recall.  A wrong "known" name puts the
robot at a place it is not at, and the triplets after it are wrong.  One core; minutes per building.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    import torch
    from agent.cli_explore import _PoseLog, budgets, landmark_table, landmark_votes
    from agent.explore import Explorer
    from agent.graph_score import score_graph
    from agent.ground_truth import behavioral_graph
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.locate import office_start_pose
    from sim.world import World
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, required=True, help="building seed (eval 1000000+, val 500000+)")
    ap.add_argument("--offices", type=int, default=8)
    ap.add_argument("--all", action="store_true", help="print every naming, not only the wrong ones")
    args = ap.parse_args(argv)
    if args.offices < 1:
        ap.error(f"--offices must be >= 1, got {args.offices}")
    torch.set_num_threads(1)
    plan = generate(args.seed, args.offices)
    truth = behavioral_graph(plan)
    world = World(plan)
    try:
        world.reset_robot(*office_start_pose(plan, "O1", 0))
        body = _PoseLog(SimBody(world), world)
        writes, names = [], []

        class Logged(Explorer):
            def _name_of(self, s):
                before = len(writes)
                name = super()._name_of(s)
                names.append((name, list(s.steps), [v[1] for v in s.views], s.side, dict(s.votes),
                              self.activations, len(writes) > before))
                return name

        def events(e):
            if e.kind == "wrote":
                writes.append((e.place, list(e.frames), list(e.regions)))

        activations, steps = budgets(args.offices)
        res = Logged(body, max_activations=activations, max_steps=steps, on_event=events).run()
        table = landmark_table(world, body.poses, writes)
        counts: Counter = Counter()
        for name, steps, regions, side, votes, act, new in names:
            seen = landmark_votes(world, body.poses, steps, regions)
            really = seen.most_common(1)[0][0] if seen else None
            ok = table.get(name) == really
            kind = "new" if new else "known"
            counts[(kind, side, "right" if ok else "wrong")] += 1
            if args.all or not ok:
                print(f"{'right' if ok else 'WRONG'} activation {act}: {kind} {side} picture named {name} "
                      f"(= {table.get(name)}), really {really}; votes {votes}")
    finally:
        world.close()
    score = score_graph(res.graph, truth, table)
    wrong = sum(v for k, v in counts.items() if k[2] == "wrong")
    print(f"namings: {sum(counts.values())}, wrong {wrong}; " +
          ", ".join(f"{k[0]} {k[1]} {k[2]} {v}" for k, v in sorted(counts.items())))
    print(f"seed {args.seed}: precision {score['precision']}, recall {score['recall']}, "
          f"{res.activations} activations, stopped: {res.stopped_by}")
    return 0


if __name__ == "__main__":
    from agent.errors import BehavenavError
    try:
        sys.exit(main())
    except BehavenavError as e:                  # bad building arguments: one line, no traceback
        sys.exit(f"explore_naming.py: error: {e}")
