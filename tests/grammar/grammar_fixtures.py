"""Small graphs and helpers for the grammar tests (imported by name: a unique module name, so it
cannot be confused with another directory's conftest).

``building`` is drawn by hand in the style of our generated buildings (agent/ground_truth.py):
offices ``O1..`` (kind office, name Office-N, some with a ``label``), corridor points ``C1r``/``EO3r``
(kind point), a junction arrival ``J1w`` (kind junction) and a hall mouth ``H1s`` (kind hall, name
Hall-1).  Walking east along C1 (direction r), north is on the left::

                 C4r-EO7r(O7 right)
                   |chs
    C5r-EO8r  chl-H1s-chr  C6r-EO9r(O9 left, O10 right)
                   |
                 EO5r (O5 "kitchen" left, O6 right)
                   |
                  C2r
                   |ccl
    C1r - EO1r - EO2r - EO3r - J1w
          O1 R   O2 L   O3 L      |ccr
                        O4 R     C3r - EO11r (O11 left) - EO12r (O12 left)

O2's door only opens to the left (no ``oor``); O3 and O4 face each other (``oio``).
"""
from __future__ import annotations

from pathlib import Path

import networkx as nx

DATA = Path(__file__).resolve().parents[1] / "data"

_EDGES = """
O1 oor EO1r
O1 ool EO1l
O2 ool EO2r
O3 ool EO3r
O3 oor EO3l
O4 oor EO3r
O4 ool EO3l
O3 oio O4
O4 oio O3
C1r cf EO1r
EO1r cf EO2r
EO2r cf EO3r
EO3r cf J1w
EO1r ior O1
EO2r iol O2
EO3r iol O3
EO3r ior O4
C1l cf EO3l
EO3l cf EO2l
EO2l cf EO1l
EO3l ior O3
EO3l iol O4
EO2l ior O2
EO1l iol O1
J1w ccl C2r
J1w ccr C3r
C2r cf EO5r
EO5r cf H1s
EO5r iol O5
EO5r ior O6
H1s chs C4r
H1s chl C5r
H1s chr C6r
C4r cf EO7r
EO7r ior O7
C5r cf EO8r
EO8r iol O8
C6r cf EO9r
EO9r iol O9
EO9r ior O10
C3r cf EO11r
EO11r cf EO12r
EO11r iol O11
EO12r iol O12
"""


def make_building() -> nx.DiGraph:
    g = nx.DiGraph()
    for line in _EDGES.strip().splitlines():
        u, b, v = line.split()
        g.add_edge(u, v, behavior=b)
    for n in g.nodes:
        if n.startswith("O"):
            g.nodes[n].update(kind="office", name=f"Office-{n[1:]}")
        elif n.startswith("J"):
            g.nodes[n].update(kind="junction", junction="J1")
        elif n.startswith("H"):
            g.nodes[n].update(kind="hall", hall="H1", name="Hall-1")
        else:
            g.nodes[n].update(kind="point")
    g.nodes["O5"]["label"] = "kitchen"
    g.nodes["O10"]["label"] = "bathroom"
    return g


def is_walk(graph: nx.DiGraph, start: str, plan: list) -> bool:
    """A plan is a walk: it starts at ``start``, each triplet is an edge with that behavior, and
    each starts where the previous one ended."""
    at = start
    for u, b, v in plan:
        if u != at or not graph.has_edge(u, v) or graph[u][v]["behavior"] != b:
            return False
        at = v
    return True
