"""Scoring learned graphs: node matching by the places nodes stand for, edge precision and recall."""
import networkx as nx
import pytest

from agent.ground_truth import behavioral_graph
from agent.graph_score import match_nodes, score_graph
from sim.floorplan import generate


@pytest.fixture(scope="module")
def truth():
    return behavioral_graph(generate(3, 8))


def _renamed(truth: nx.DiGraph) -> nx.DiGraph:
    """The ground truth as an explorer would name it: landmarks for pictures, door sides, no ids."""
    g = nx.DiGraph()
    name = {}
    for n, a in truth.nodes(data=True):
        if a["kind"] in ("office", "hall", "junction"):
            name[n] = f"lm-{n}"
            g.add_node(name[n], kind=a["kind"], landmark=f"L{n}")
        elif a.get("doors"):
            name[n] = f"door-{n}"
            sides = {o: "left" if truth.edges[n, o]["behavior"] == "iol" else "right" for o in a["doors"]}
            g.add_node(name[n], kind="point", doors={f"L{o}": s for o, s in sides.items()})
        else:
            name[n] = f"start-{n}"
            g.add_node(name[n], kind="point")
    for u, v, b in truth.edges(data="behavior"):
        g.add_edge(name[u], name[v], behavior=b)
    return g


def test_ground_truth_scores_perfectly(truth):
    s = score_graph(truth, truth)
    assert s["precision"] == 1.0 and s["recall"] == 1.0
    assert s["missing_places"] == [] and s["spurious_places"] == [] and s["duplicate_places"] == []


def test_nodes_match_by_landmarks_doors_and_edges(truth):
    g = _renamed(truth)
    places = {f"L{n}": n for n, k in truth.nodes(data="kind") if k in ("office", "hall", "junction")}
    m = match_nodes(g, truth, places)
    assert m == {f"{'lm' if truth.nodes[n]['kind'] != 'point' else ('door' if truth.nodes[n].get('doors') else 'start')}-{n}": n
                 for n in truth.nodes}
    s = score_graph(g, truth, places)
    assert (s["precision"], s["recall"]) == (1.0, 1.0)
    # without the landmark table nothing with a picture can be matched
    assert score_graph(g, truth)["recall"] == 0.0


def test_wrong_missing_and_spurious_are_counted(truth):
    g = truth.copy()
    cf = [(u, v) for u, v, b in truth.edges(data="behavior") if b == "cf"][:2]
    g.remove_edges_from(cf)
    g.add_edge("O1", "O2", behavior="oio")            # not in this building
    g.add_node("mystery", kind="office", landmark="L?")
    g.add_edge("mystery", "EO1r", behavior="oor")
    s = score_graph(g, truth)
    n = truth.number_of_edges()
    assert s["edges"] == {"learned": n - 2 + 2, "truth": n, "correct": n - 2}
    assert s["recall"] == round((n - 2) / n, 4)
    assert s["precision"] == round((n - 2) / n, 4)
    assert s["per_behavior"]["cf"]["recall"] < 1.0 and s["per_behavior"]["oio"]["precision"] < 1.0
    assert "O1 oio O2" in s["wrong_edges"] and "?mystery oor EO1r" in s["wrong_edges"]
    assert s["spurious_places"] == ["mystery"]
    assert sorted(s["missing_edges"]) == sorted(f"{u} cf {v}" for u, v in cf)


def test_diff_png(truth, tmp_path):
    from PIL import Image
    from sim.graph_diff_png import save_graph_diff_png
    g = truth.copy()
    g.remove_edge(*next(iter(truth.edges)))
    path = save_graph_diff_png(generate(3, 8), truth, score_graph(g, truth), tmp_path / "d.png", scale_px_per_m=8)
    im = Image.open(path)
    assert im.width > 3 * 300 and im.height > 200


def test_where_learned_pictures_hang_is_judged_by_the_building():
    """``picture_past_right`` counts a learned door point's picture as right when it says what the
    building has in that point's direction (sim.tour.picture_sides), wrong when the opposite."""
    from agent.cli_explore import picture_past_right
    from sim.tour import picture_sides
    plan = generate(3, 8)
    truth = behavioral_graph(plan)
    sides = picture_sides(plan)
    point = next(n for n, a in truth.nodes(data=True) if a.get("doors") and a.get("direction") in ("r", "l"))
    office = truth.nodes[point]["doors"][0]
    past = sides[office] * (1 if truth.nodes[point]["direction"] == "r" else -1) > 0
    g = nx.DiGraph()
    g.add_node("door-L1-left", kind="point", picture_past={"L1": past, "L2": not past})
    table = {"L1": office, "L2": office}
    got = picture_past_right(g, truth, plan, {"door-L1-left": point}, table)
    assert got == {"learned": 2, "right": 1}
