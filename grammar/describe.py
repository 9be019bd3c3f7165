"""Plans back into English: how a person would say a triplet plan.

Used by the demo and the REPL to show a plan in words, and by tests as a round trip through the
grammar (describe, then translate: the same plan must come back).
"""
from __future__ import annotations

import networkx as nx

from agent.graph import Triplet

_SIDE = {"l": "left", "r": "right"}
_ORDINAL = ["first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth"]


def _place_name(graph: nx.DiGraph, node: str) -> str:
    attrs = graph.nodes[node]
    if attrs.get("label"):
        return f"the {attrs['label']}"
    name = str(attrs.get("name", node))
    return name.replace("-", " ").lower() if attrs.get("kind") in ("office", "room", "kitchen", "bathroom") else name


def _doors_passed(graph: nx.DiGraph, run: list[Triplet], behavior: str) -> int:
    """How many doors on the entry's side the robot passes after the start of a cf run (the entry's own
    door included): the count behind "the third door on the left"."""
    points = [v for _, _, v in run]
    return sum(1 for p in points if any(b == behavior for _, _, b in graph.out_edges(p, data="behavior")))


def describe(plan: list[Triplet], graph: nx.DiGraph) -> str:
    """One sentence per activation, e.g. "Leave the office and turn right. Take the second door on the left."""
    sentences: list[str] = []
    i = 0
    while i < len(plan):
        u, b, v = plan[i]
        if b in ("ool", "oor"):
            sentences.append(f"leave the office and turn {_SIDE[b[-1]]}")
        elif b == "oio":
            sentences.append(f"go into {_place_name(graph, v)}, directly across")
        elif b == "cf":
            j = i
            while j < len(plan) and plan[j][1] == "cf":
                j += 1
            run = plan[i:j]
            nxt = plan[j] if j < len(plan) else None
            if nxt and nxt[1] in ("iol", "ior"):
                n = _doors_passed(graph, run, nxt[1])
                side = _SIDE[nxt[1][-1]]
                ordinal = _ORDINAL[n - 1] if 0 < n <= len(_ORDINAL) else None
                where = f"the {ordinal} door on the {side}" if ordinal else f"on the {side}"
                sentences.append(f"{_place_name(graph, nxt[2])} is {where}")
                i = j + 1
                continue
            if nxt is None:
                sentences.append("follow the corridor")
            i = j
            continue
        elif b in ("iol", "ior"):
            sentences.append(f"{_place_name(graph, v)} is right there on the {_SIDE[b[-1]]}")
        elif b == "ccc":
            sentences.append("go straight through the intersection")
        elif b in ("ccl", "ccr"):
            sentences.append(f"at the intersection turn {_SIDE[b[-1]]}")
        elif b == "chs":
            sentences.append("go straight across the hall")
        elif b in ("chl", "chr"):
            sentences.append(f"cross the hall and take the exit on the {_SIDE[b[-1]]}")
        i += 1
    return " ".join(s[0].upper() + s[1:] + "." for s in sentences)
