"""The ``behavenav`` console script: one entry point, one module per subcommand.

Each subcommand module exposes ``register(subparsers)``, which adds its parser and sets
``func(args) -> int``.  Modules are imported lazily by name so that ``behavenav translate`` does not pay
for importing torch or pybullet.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from agent.errors import BehavenavError

#: subcommand name -> module that implements it
COMMANDS: dict[str, str] = {
    "demo": "agent.cli_demo",
    "world": "sim.cli_world",
    "translate": "grammar.cli_translate",
    "datagen": "sim.cli_datagen",
    "train": "agent.cli_train",
    "eval": "agent.cli_eval",
    "go": "agent.cli_go",
    "repl": "agent.cli_repl",
    "replay": "agent.cli_replay",
    "explore": "agent.cli_explore",
}

_HELP = {
    "demo": "generate a building, give the robot a direction in English, run it",
    "world": "generate a building, print its summary, write PNGs and its behavioral graph",
    "translate": "turn English directions (one per line on stdin) into triplet plans",
    "datagen": "record expert demonstrations of the behaviors into a sharded dataset",
    "train": "train behaviors and perception models from a dataset",
    "eval": "evaluate behaviors, perception or missions on unseen buildings",
    "go": "plan a mission between two places and execute it by vision",
    "repl": "type directions in English, watch the robot follow them",
    "replay": "replay REPL transcripts headless and check their outcomes",
    "explore": "let the robot explore a building by itself and score the graph it learns",
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="behavenav",
        description="Behavioral indoor navigation: worlds, behaviors, graphs and plain-English directions.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in COMMANDS.items():
        if only is not None and name != only:
            sub.add_parser(name, help=_HELP.get(name))
            continue
        importlib.import_module(module).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = argv[0] if argv and argv[0] in COMMANDS else None
    parser = build_parser(only=command)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0 if not argv else 2
    try:
        return int(args.func(args) or 0)
    except BehavenavError as exc:
        print(f"behavenav {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"behavenav {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
