"""``behavenav eval WHAT``: the paper's tables, re-run on buildings never used for training.

Each evaluation lives in its own module exposing ``register(subparsers)``:
``behaviors`` (Table 2, closed loop), ``perception`` (pd / lmpd accuracy), ``missions`` (Table 3).
"""
from __future__ import annotations

import argparse
import importlib

EVALUATIONS = {
    "behaviors": "agent.eval_behaviors",
    "perception": "agent.eval_perception",
    "missions": "agent.eval_missions",
}


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("eval", help="evaluate behaviors, perception or missions on unseen buildings")
    sub = p.add_subparsers(dest="what", metavar="WHAT")
    for name, module in EVALUATIONS.items():
        try:
            importlib.import_module(module).register(sub)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
            sub.add_parser(name, help="(not available yet)").set_defaults(func=_missing(name))
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])
    return p


def _missing(name: str):
    def run(args) -> int:
        from agent.errors import BehavenavError
        raise BehavenavError(f"`eval {name}` is not implemented yet")
    return run
