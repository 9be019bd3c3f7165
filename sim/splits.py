"""Which buildings are for training and which for evaluation — one rule, used by every command.

Evaluation buildings are never training buildings: their seeds live in disjoint ranges.
"""
from __future__ import annotations

from agent.errors import BehavenavError

SPLITS = ("train", "val", "eval")
_BASE = {"train": 0, "val": 500_000, "eval": 1_000_000}
_SPAN = 500_000


def building_seed(split: str, index: int) -> int:
    """The floor-plan seed of the ``index``-th building of ``split``."""
    if split not in _BASE:
        raise BehavenavError(f"unknown split {split!r}; accepted: {', '.join(SPLITS)}")
    if not 0 <= index < _SPAN:
        raise BehavenavError(f"building index must be in [0, {_SPAN}), got {index}")
    return _BASE[split] + index


def split_of(seed: int) -> str:
    """The split a floor-plan seed belongs to."""
    for name in reversed(SPLITS):
        if seed >= _BASE[name]:
            return name
    raise BehavenavError(f"seed must be >= 0, got {seed}")
