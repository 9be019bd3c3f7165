"""``behavenav translate``: English directions on stdin -> one JSON plan per line on stdout.

    behavenav translate --graph map.json --start O-3 [--explain] < directions.txt

Problems with the whole run (graph file, start node) are one-line errors (exit 2); problems with
one instruction go in that line's ``"error"`` field and the run goes on.  Nothing is executed.
"""
from __future__ import annotations

import argparse
import json
import sys

from agent.errors import BehavenavError
from agent.graph import load_graph


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "translate", help="turn English directions (one per line on stdin) into triplet plans",
        description="Read one instruction per line on stdin; print one JSON object per line: "
                    '{"instruction", "plan": [[from, behavior, to], ...], "goal", "error", "ambiguous"}.')
    p.add_argument("--graph", required=True, metavar="FILE",
                   help="behavioral graph: node-link JSON or triplet text")
    p.add_argument("--start", required=True, metavar="NODE", help="the place the robot starts in")
    p.add_argument("--explain", action="store_true", help="add the parsed route (ir) and the grounding trace")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from grammar.ground import GraphIndex  # lazily: keeps `behavenav --help` fast
    from grammar.translate import translate

    graph = load_graph(args.graph)
    if args.start not in graph:
        some = ", ".join(sorted(map(str, graph.nodes))[:6])
        raise BehavenavError(f"--start {args.start!r} is not a node of {args.graph}; "
                             f"nodes include: {some}{', ...' if graph.number_of_nodes() > 6 else ''}")
    gi = GraphIndex(graph)
    out = sys.stdout
    for raw in sys.stdin:
        line = raw.rstrip("\r\n")  # blank lines get an error line too: output stays aligned with input
        try:
            result = translate(line, gi, args.start, explain=args.explain)
        except BehavenavError as exc:  # translate reports per line; this is a safety net
            result = {"instruction": line, "plan": [], "goal": None, "error": str(exc), "ambiguous": False}
        out.write(json.dumps(result, ensure_ascii=False) + "\n")
        out.flush()
    return 0
