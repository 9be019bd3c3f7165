"""Place-to-place plans on a behavioral graph: fewest behavior activations first.

Consecutive ``cf`` triplets are executed as one activation (the robot just keeps following the
corridor), so a plan's cost is its number of activations, then its number of triplets.
"""
from __future__ import annotations

import heapq
import itertools

import networkx as nx

from agent.errors import BehavenavError
from agent.graph import Triplet, format_triplet

_ACTIVATION = 1_000_000  # an activation costs more than any number of extra triplets


def activations(plan: list[Triplet]) -> int:
    """Number of behavior activations: runs of ``cf`` count once."""
    count, prev = 0, None
    for _, b, _ in plan:
        if not (b == "cf" and prev == "cf"):
            count += 1
        prev = b
    return count


def check_place(graph: nx.DiGraph, node: str, role: str = "place") -> None:
    """Raise a clear error if ``node`` is not in the graph, suggesting close names."""
    if node in graph:
        return
    known = sorted(map(str, graph.nodes))
    close = [n for n in known if n.lower().startswith(str(node)[:2].lower())][:8] or known[:8]
    raise BehavenavError(f"unknown {role} {node!r}; places in this graph include: {', '.join(close)}")


def same_place(graph: nx.DiGraph, node: str) -> set[str]:
    """``node`` and, for an office, the offices marked by another name of its picture where the graph
    says so twice: a ``same_picture`` pair (keys that agree) whose two names also hang on one side of the
    door points of a ``same_stop`` cf (one door, see :func:`agent.picture_merge.same_stop_pairs`).  An
    explored graph can keep one office under two names, and either is that office.  Keys alone are
    not enough: eval 1000018 paired O5's picture with O7's (cosine 0.88), and a plan to O7 then
    ended in O5."""
    pairs = graph.graph.get("same_picture")
    name, kind = graph.nodes[node].get("landmark"), graph.nodes[node].get("kind")
    if not pairs or name is None or kind != "office":
        return {node}
    from agent.picture_merge import same_stop_pairs
    one_door = same_stop_pairs(graph)
    names = {name}
    for pair in pairs:
        if name in pair and frozenset(pair) in one_door:
            names |= set(pair)
    if len(names) == 1:
        return {node}
    return {node} | {n for n, a in graph.nodes(data=True) if a.get("kind") == "office" and a.get("landmark") in names}


def plan_route(graph: nx.DiGraph, start: str, goal: str) -> list[Triplet]:
    """The plan from ``start`` to ``goal`` with the fewest activations (then fewest triplets); it may
    end at another name of the goal's place (:func:`same_place`) when that one is nearer."""
    check_place(graph, start, "start place")
    check_place(graph, goal, "goal place")
    goals = same_place(graph, goal)
    if start in goals:
        return []
    tie = itertools.count()
    # state: (node, arrived by cf?)
    best: dict[tuple[str, bool], int] = {(start, False): 0}
    back: dict[tuple[str, bool], tuple[tuple[str, bool], str]] = {}
    heap = [(0, next(tie), (start, False))]
    while heap:
        cost, _, state = heapq.heappop(heap)
        node, by_cf = state
        if node in goals:
            plan: list[Triplet] = []
            while state in back:
                prev, behavior = back[state]
                plan.append((prev[0], behavior, state[0]))
                state = prev
            return plan[::-1]
        if cost > best.get(state, cost):
            continue
        for _, nxt, behavior in graph.out_edges(node, data="behavior"):
            step = 1 if (behavior == "cf" and by_cf) else _ACTIVATION + 1
            new = (nxt, behavior == "cf")
            if cost + step < best.get(new, float("inf")):
                best[new] = cost + step
                back[new] = (state, behavior)
                heapq.heappush(heap, (cost + step, next(tie), new))
    raise BehavenavError(f"no route from {start} to {goal}: {goal} cannot be reached from {start} in this graph")


def format_plan(plan: list[Triplet]) -> str:
    """One triplet per line in the paper's notation."""
    return "\n".join(format_triplet(t) for t in plan)
