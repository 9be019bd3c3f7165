"""The ground-truth behavioral graph of a floor plan.

Only experts, dataset labels and scorers may look at it; the executor and explorer never do.
The graph is positional: along each corridor and each traversal direction, ``cf`` edges join
successive decision points (corridor start, office entrances, junction or hall arrival), so
"the third door on the right" is the third ``ior`` branch met while following ``cf`` edges.
"""
from __future__ import annotations

import math

import networkx as nx

from sim.floorplan import (CORRIDOR_WIDTH, HALL_HALF, OPPOSITE, SIDE_VEC, Corridor, FloorPlan)
from sim.places import corridor_start_id, entrance_id, hall_mouth_id, junction_arrival_id

MERGE_DISTANCE = 0.75   # doors closer than this along a corridor share one decision point
START_OFFSET = 0.5      # a corridor start / arrival point lies this far outside the junction or hall


def _side_of_end(c: Corridor, end_index: int) -> str:
    """Which side of the junction/hall at end ``end_index`` (0: s0, 1: s1) the corridor attaches to."""
    if c.axis == "x":
        return "e" if end_index == 0 else "w"
    return "n" if end_index == 0 else "s"


def _leaving_direction(c: Corridor, side: str) -> str:
    """Direction (r/l) of a robot that leaves a junction/hall by ``side`` into corridor ``c``."""
    return "r" if side in ("e", "n") else "l"


def _reach(kind: str) -> float:
    return (CORRIDOR_WIDTH / 2 if kind == "junction" else HALL_HALF) + START_OFFSET


def behavioral_graph(plan: FloorPlan) -> nx.DiGraph:
    """Extract the behavioral graph of ``plan`` (see module docstring for the node names)."""
    g = nx.DiGraph(seed=plan.seed, offices=len(plan.offices), source="behavenav floor plan")
    for o in plan.offices:
        cx, cy = o.rect.center
        attrs = {"kind": "office", "name": o.name, "x": cx, "y": cy}
        if o.label:
            attrs["label"] = o.label
        g.add_node(o.id, **attrs)

    by_corridor: dict[str, list] = {}
    for o in plan.offices:
        by_corridor.setdefault(o.door.corridor, []).append(o)

    for c in plan.corridors:
        doors = sorted(by_corridor.get(c.id, []), key=lambda o: (o.door.s, o.number))
        groups: list[list] = []
        for o in doors:
            if groups and o.door.s - groups[-1][-1].door.s < MERGE_DISTANCE:
                groups[-1].append(o)
            else:
                groups.append([o])
        for direction in ("r", "l"):
            heading = c.heading(direction)
            hx, hy = math.cos(heading), math.sin(heading)
            origin_i, dest_i = (0, 1) if direction == "r" else (1, 0)
            sign = 1 if direction == "r" else -1
            chain: list[str] = []
            origin_kind, _ = c.ends[origin_i]
            if origin_kind in ("junction", "hall"):
                s = (c.s0, c.s1)[origin_i] + sign * _reach(origin_kind)
                node = corridor_start_id(c.id, direction)
                x, y = c.point(s)
                g.add_node(node, kind="point", name=f"start of corridor {c.id} ({direction})",
                           corridor=c.id, direction=direction, s=s, x=x, y=y, heading=heading)
                chain.append(node)
            ordered = groups if direction == "r" else groups[::-1]
            for group in ordered:
                node = entrance_id(min(o.number for o in group), direction)
                s = sum(o.door.s for o in group) / len(group)
                x, y = c.point(s)
                g.add_node(node, kind="point", name=f"entrance of {', '.join(o.id for o in group)} ({direction})",
                           corridor=c.id, direction=direction, s=s, x=x, y=y, heading=heading,
                           doors=[o.id for o in group])
                chain.append(node)
                for o in group:
                    into_x, into_y = -o.door.normal[0], -o.door.normal[1]
                    left = (-hy) * into_x + hx * into_y > 0
                    g.add_edge(node, o.id, behavior="iol" if left else "ior")
                    # leaving the office: facing out (normal), turning left/right onto this direction
                    nx_, ny_ = o.door.normal
                    left_turn = (-ny_, nx_)
                    turned_left = left_turn[0] * hx + left_turn[1] * hy > 0.5
                    g.add_edge(o.id, node, behavior="ool" if turned_left else "oor")
            dest_kind, dest_id = c.ends[dest_i]
            if dest_kind in ("junction", "hall"):
                side = _side_of_end(c, dest_i)
                s = (c.s0, c.s1)[dest_i] - sign * _reach(dest_kind)
                x, y = c.point(s)
                if dest_kind == "junction":
                    node = junction_arrival_id(dest_id, side)
                    g.add_node(node, kind="junction", name=f"junction {dest_id} from the {side}",
                               junction=dest_id, side=side, x=x, y=y, heading=heading)
                else:
                    node = hall_mouth_id(dest_id, side)
                    hall = next(h for h in plan.halls if h.id == dest_id)
                    g.add_node(node, kind="hall", name=hall.name, hall=dest_id, side=side,
                               x=x, y=y, heading=heading)
                chain.append(node)
            for a, b in zip(chain, chain[1:]):
                g.add_edge(a, b, behavior="cf")

    # facing doors: out of one office straight into the other
    for c in plan.corridors:
        doors = by_corridor.get(c.id, [])
        for a in doors:
            for b in doors:
                if a is not b and a.door.s == b.door.s and a.door.normal != b.door.normal:
                    g.add_edge(a.id, b.id, behavior="oio")

    # turning at junctions and crossing halls
    cmap = {c.id: c for c in plan.corridors}
    places = [(j.id, j.arms, "cc", junction_arrival_id) for j in plan.junctions]
    places += [(h.id, h.exits, "ch", hall_mouth_id) for h in plan.halls]
    for pid, arms, prefix, arrival_id in places:
        for side in arms:
            here = arrival_id(pid, side)
            hx, hy = -SIDE_VEC[side][0], -SIDE_VEC[side][1]
            turns = {"straight": (hx, hy), "left": (-hy, hx), "right": (hy, -hx)}
            suffix = {"straight": "s" if prefix == "ch" else "c", "left": "l", "right": "r"}
            for turn, vec in turns.items():
                out = next(k for k, v in SIDE_VEC.items() if v == vec)
                if out not in arms or out == side:
                    continue
                corridor = cmap[arms[out]]
                target = corridor_start_id(corridor.id, _leaving_direction(corridor, out))
                g.add_edge(here, target, behavior=prefix + suffix[turn])
    return g


def summary(graph: nx.DiGraph) -> dict[str, int]:
    """Edges per behavior (the vocabulary's order), for the CLI and tests."""
    from agent.vocabulary import BEHAVIORS
    counts = {b: 0 for b in BEHAVIORS}
    for _, _, b in graph.edges(data="behavior"):
        counts[b] += 1
    return counts
