"""``behavenav repl``: type directions in English and watch the robot follow them.

A building is generated (or a graph file is loaded as the robot's map), the robot stands in an office,
and each line is a direction or a :command (:help lists them).  Ctrl-C stops a running mission, Ctrl-D or
:quit leaves.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("repl", help="type directions in English, watch the robot follow them",
                              description=__doc__.split("\n\n")[1])
    p.add_argument("--seed", type=int, default=None, metavar="N", help="building seed (default 0, or the graph's)")
    p.add_argument("--offices", type=int, default=None, metavar="K", help="offices in the building (default 16)")
    p.add_argument("--graph", default=None, metavar="FILE",
                   help="the robot's map: node-link JSON or triplet text (behavenav world --graph-out)")
    p.add_argument("--start", default="O1", metavar="OFFICE", help="where the robot stands (default O1)")
    p.add_argument("--executor", choices=("auto", "vision", "expert"), default="auto",
                   help="vision (camera images only), expert (ground truth) or auto (vision where installed)")
    p.add_argument("--gui", action="store_true", help="open a PyBullet window (needs a display)")
    p.add_argument("--history", default=str(Path.home() / ".behavenav_history"), metavar="FILE",
                   help="where typed lines are remembered (default ~/.behavenav_history)")
    p.set_defaults(func=run)
    return p


def _write(text: str) -> None:
    sys.stdout.write(text)
    sys.stdout.flush()


def run(args: argparse.Namespace) -> int:
    from agent.errors import BehavenavError
    from agent.repl import Session, run_repl
    if args.offices is not None and args.offices < 1:
        raise BehavenavError(f"--offices must be a positive number of offices, got {args.offices}")
    if args.gui:
        from sim.world import check_gui_available
        check_gui_available()
    if args.graph is None:
        seed, offices = (0 if args.seed is None else args.seed), (16 if args.offices is None else args.offices)
    else:
        seed, offices = args.seed, args.offices
    from agent.api import one_thread
    one_thread()
    session = Session(seed=seed, offices=offices, graph=args.graph, start=args.start, executor=args.executor,
                      gui=args.gui, say=print, write=_write)
    try:
        if not sys.stdin.isatty():            # piped input: one line at a time, no prompt
            print(session.banner())
            for line in sys.stdin:
                session.handle(line)
                if session.done:
                    break
            return 0
        return run_repl(session, history_file=args.history)
    finally:
        session.close()
