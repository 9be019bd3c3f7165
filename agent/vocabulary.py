"""The behavior vocabulary of the paper (Appendix, Table "Notation") — the one source of truth.

Every module that names a behavior (graph, expert, datasets, models, grammar) imports it from here.
"""
from __future__ import annotations

#: Navigational behaviors, in the paper's order, plus ``oio`` (exit and enter the door directly across).
BEHAVIORS: tuple[str, ...] = (
    "ool", "oor", "cf", "iol", "ior", "chs", "chl", "chr", "ccc", "ccl", "ccr", "oio",
)

DESCRIPTIONS: dict[str, str] = {
    "ool": "out of office, take left",
    "oor": "out of office, take right",
    "cf": "follow corridor to the next decision point",
    "iol": "enter office on the left",
    "ior": "enter office on the right",
    "chs": "cross hall, continue straight",
    "chl": "cross hall, take left",
    "chr": "cross hall, take right",
    "ccc": "change corridor, straight",
    "ccl": "change corridor to the left",
    "ccr": "change corridor to the right",
    "oio": "out of office, into the office directly across",
}

#: The subgoal one-hot of each behavior (paper §III-B): which way the behavior ends up going.
SUBGOALS: tuple[str, ...] = ("left", "right", "straight")
SUBGOAL_OF: dict[str, str] = {
    "ool": "left", "oor": "right", "cf": "straight", "iol": "left", "ior": "right",
    "chs": "straight", "chl": "left", "chr": "right",
    "ccc": "straight", "ccl": "left", "ccr": "right", "oio": "straight",
}

#: Behavior families: one learned network per family, steered by the subgoal one-hot.
FAMILY_OF: dict[str, str] = {
    "ool": "oo", "oor": "oo", "cf": "cf", "iol": "io", "ior": "io",
    "chs": "ch", "chl": "ch", "chr": "ch", "ccc": "cc", "ccl": "cc", "ccr": "cc", "oio": "oio",
}

#: Place kinds used as the ``kind`` node attribute.
PLACE_KINDS: tuple[str, ...] = ("office", "hall", "junction", "point", "room", "kitchen", "bathroom")

#: Place types that the place detector ``pd`` tells apart.
PLACE_TYPES: tuple[str, ...] = ("office", "corridor", "hall")


def check_behavior(name: str) -> str:
    """Return ``name`` if it is a known behavior, else raise a ValueError listing the vocabulary."""
    if name not in BEHAVIORS:
        raise ValueError(f"unknown behavior {name!r}; known behaviors: {' '.join(BEHAVIORS)}")
    return name
