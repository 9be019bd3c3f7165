"""A PNG of how a learned behavioral graph differs from the ground truth: three maps side by side.

Left: the learned edges that are right; middle: what the learned graph misses (ground-truth edges and
places); right: learned edges that are wrong, drawn between the ground-truth places their ends were
matched to (:func:`agent.graph_score.match_nodes`).  Each panel is :func:`sim.map_png.render_map` of the
building with that part of the graph, so colours, arrows and legends are the map's own.  Learned places
that match nothing have no position; the right panel's title counts them.
"""
from __future__ import annotations

from pathlib import Path

import networkx as nx
from PIL import Image

from sim.png import save_png
from sim.floorplan import FloorPlan
from sim.map_png import auto_scale, render_map


def _subgraph(truth: nx.DiGraph, triplets: list[tuple[str, str, str]], extra_nodes=()) -> nx.DiGraph:
    g = nx.DiGraph()
    for node in extra_nodes:
        g.add_node(node, **truth.nodes[node])
    for u, b, v in triplets:
        if u in truth and v in truth:
            g.add_node(u, **truth.nodes[u])
            g.add_node(v, **truth.nodes[v])
            g.add_edge(u, v, behavior=b)
    return g


def render_graph_diff(plan: FloorPlan, truth: nx.DiGraph, score: dict,
                      scale_px_per_m: float | None = None) -> Image.Image:
    """The three panels for ``score`` (a :func:`agent.graph_score.score_graph` dict) as one PIL image."""
    split = [tuple(e.split(" ")) for e in score["wrong_edges"]]
    wrong = [t for t in split if not (t[0].startswith("?") or t[2].startswith("?"))]
    unplaced = len(split) - len(wrong)
    truth_edges = {(u, b, v) for u, v, b in truth.edges(data="behavior")}
    missing = {tuple(e.split(" ")) for e in score["missing_edges"]}
    right = sorted(truth_edges - missing)
    scale = auto_scale(plan) * 0.6 if scale_px_per_m is None else scale_px_per_m
    p, r = score["precision"], score["recall"]
    pct = lambda v: "-" if v is None else f"{100 * v:.1f}%"
    panels = [
        render_map(plan, _subgraph(truth, right), scale_px_per_m=scale,
                   title=f"right: {len(right)} edges (precision {pct(p)}, recall {pct(r)})"),
        render_map(plan, _subgraph(truth, sorted(missing), score["missing_places"]), scale_px_per_m=scale,
                   title=f"missing: {len(missing)} edges, {len(score['missing_places'])} places"),
        render_map(plan, _subgraph(truth, wrong), scale_px_per_m=scale,
                   title=f"wrong: {len(split)} edges ({unplaced} not drawn), "
                         f"{len(score['spurious_places'])} unmatched places"),
    ]
    out = Image.new("RGB", (sum(im.width for im in panels), max(im.height for im in panels)), (255, 255, 255))
    x = 0
    for im in panels:
        out.paste(im, (x, out.height - im.height))   # maps bottom-aligned
        x += im.width
    return out


def save_graph_diff_png(plan: FloorPlan, truth: nx.DiGraph, score: dict, path: str | Path,
                        scale_px_per_m: float | None = None) -> Path:
    """Write :func:`render_graph_diff` as PNG at ``path``; returns the path."""
    return save_png(render_graph_diff(plan, truth, score, scale_px_per_m), path, "graph difference picture")
