"""``behavenav train``: train one model or all of them from a datagen dataset.

Model families register here by module: each module exposes ``MODELS`` (names it trains) and
``train(model, data, out, epochs, seed, init=None) -> dict`` (a report with at least the output weight
path; ``init``, a weight file to start from, is passed only when ``--init`` is given).
"""
from __future__ import annotations

import argparse
import importlib
import json

from agent.errors import BehavenavError

#: module -> trains these models (names are checked against the module's own MODELS at run time)
TRAINERS = ("agent.train_behaviors", "agent.train_perception")


def _registry() -> dict[str, object]:
    models: dict[str, object] = {}
    for name in TRAINERS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        for m in module.MODELS:
            models[m] = module
    return models


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("train", help="train behaviors and perception models from a dataset",
                              description="Train a model (or all) on a `behavenav datagen` dataset; writes "
                                          "OUT/<model>.pt, a loss plot OUT/<model>-loss.png and a report.")
    p.add_argument("--model", required=True, metavar="NAME|all", help="model to train, or 'all'")
    p.add_argument("--data", required=True, metavar="DIR", help="dataset folder (with manifest.json)")
    p.add_argument("--out", required=True, metavar="DIR", help="where weights, plots and reports go")
    p.add_argument("--epochs", type=int, default=None, metavar="E", help="epochs (default: the model's own)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--init", default=None, metavar="PATH",
                   help="start from this weight file instead of random weights (fine-tuning; same architecture, "
                        "e.g. oio from agent/weights/oo.pt); one --model only")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    models = _registry()
    if args.model != "all" and args.model not in models:
        raise BehavenavError(f"unknown model {args.model!r}; accepted: all {' '.join(models) or '(none installed)'}")
    if args.epochs is not None and args.epochs < 1:
        raise BehavenavError(f"--epochs must be >= 1, got {args.epochs}")
    if args.init is not None and args.model == "all":
        raise BehavenavError("--init starts one model from a weight file; give --model NAME, not all")
    names = list(models) if args.model == "all" else [args.model]
    extra = {} if args.init is None else {"init": args.init}
    for name in names:
        report = models[name].train(name, args.data, args.out, args.epochs, args.seed, **extra)
        print(json.dumps({"model": name, **report}, default=str))
    return 0
