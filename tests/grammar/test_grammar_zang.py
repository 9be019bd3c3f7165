"""Real people's words on two reconstructed Zang maps (tests/data/zang_*; see zang_README.md).

Not the benchmark (benchmarks/translate_zang.py is): a small excerpt that keeps the whole path -
node-link maps as shipped, human text, gold plans - honest, and a few route-language examples that
need turns, halls and ordinals rather than a place name.
"""
from __future__ import annotations

import json

import pytest
from grammar_fixtures import DATA, is_walk

from agent.graph import load_graph
from grammar.ground import GraphIndex
from grammar.translate import translate


@pytest.fixture(scope="module")
def excerpt():
    rows = [json.loads(line) for line in (DATA / "zang_dev_excerpt.jsonl").read_text().splitlines() if line]
    maps = {m: GraphIndex(load_graph(DATA / f"zang_{m}.json")) for m in sorted({r["map"] for r in rows})}
    return rows, maps


def test_every_instruction_gives_a_valid_plan_or_an_error(excerpt):
    rows, maps = excerpt
    for r in rows:
        out = translate(r["instruction"], maps[r["map"]], r["start"])
        assert set(out) >= {"instruction", "plan", "goal", "error"}
        if out["error"] is None:
            assert out["plan"] and is_walk(maps[r["map"]].graph, r["start"], out["plan"])
        else:
            assert out["plan"] == [] and out["goal"] is None


def test_most_goals_and_plans_match_the_gold(excerpt):
    """A regression guard well below what the translator does on these maps (about 2/3)."""
    rows, maps = excerpt
    outs = [translate(r["instruction"], maps[r["map"]], r["start"]) for r in rows]
    goal = sum(o["goal"] == r["goal"] for o, r in zip(outs, rows)) / len(rows)
    exact = sum([p[2] for p in o["plan"]] == r["gold_nodes"][1:] for o, r in zip(outs, rows)) / len(rows)
    assert goal >= 0.6 and exact >= 0.6, (goal, exact)


@pytest.mark.parametrize("rid", ["dev-00637", "dev-00846", "dev-00795", "dev-00869"])
def test_route_language_without_a_place_name(excerpt, rid):
    rows, maps = excerpt
    (r,) = [r for r in rows if r["id"] == rid]
    out = translate(r["instruction"], maps[r["map"]], r["start"])
    assert [b for _, b, _ in out["plan"]] == r["gold_behaviors"], r["instruction"]
