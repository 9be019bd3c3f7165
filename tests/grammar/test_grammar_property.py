"""Whatever the input, translate returns either a valid plan or a clear error - never an exception."""
from __future__ import annotations

import json

from grammar_fixtures import DATA, is_walk, make_building
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from grammar.ground import GraphIndex
from grammar.translate import translate

GRAPH = make_building()
INDEX = GraphIndex(GRAPH)
STARTS = sorted(n for n in GRAPH.nodes if n.startswith("O")) + ["EO2r", "J1w", "H1s"]
REAL = [json.loads(line)["instruction"]
        for line in (DATA / "zang_dev_excerpt.jsonl").read_text().splitlines() if line]
WORDS = ("exit leave out enter into turn take make left right straight across opposite first second "
         "third 2nd next last door room office kitchen bathroom hall hallway corridor coridor end "
         "intersection corner junction at until past before after to through and then , . ; ! ? - "
         "office-3 room 10 O-3 hall-0 the a your on of is will be again around immediately 0 1 2 99 "
         "if has with between where from start").split()


def check(text: str, start: str) -> None:
    out = translate(text, INDEX, start)
    assert out["instruction"] == text
    if out["error"] is None:
        assert out["plan"] and is_walk(GRAPH, start, out["plan"]) and out["goal"] == out["plan"][-1][2]
    else:
        assert isinstance(out["error"], str) and out["error"].strip() and "\n" not in out["error"]
        assert out["plan"] == [] and out["goal"] is None


@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(max_size=120), st.sampled_from(STARTS))
def test_random_text(text, start):
    check(text, start)


@settings(max_examples=1500, deadline=None)
@given(st.lists(st.sampled_from(WORDS), max_size=25).map(" ".join), st.sampled_from(STARTS))
def test_random_route_words(text, start):
    check(text, start)


@st.composite
def mangled(draw):
    """A real instruction with characters dropped, doubled, swapped in case, or junk inserted."""
    text = list(draw(st.sampled_from(REAL)))
    for _ in range(draw(st.integers(0, 12))):
        if not text:
            break
        i = draw(st.integers(0, len(text) - 1))
        op = draw(st.sampled_from(["drop", "double", "case", "junk"]))
        if op == "drop":
            del text[i]
        elif op == "double":
            text.insert(i, text[i])
        elif op == "case":
            text[i] = text[i].swapcase()
        else:
            text.insert(i, draw(st.sampled_from(list("-,.;!?()[]&'\"\n\t0123456789") + ["\u00e9", "\u2019", "\x00"])))
    return "".join(text)


@settings(max_examples=1500, deadline=None)
@given(mangled(), st.sampled_from(STARTS))
def test_mangled_real_instructions(text, start):
    check(text, start)
