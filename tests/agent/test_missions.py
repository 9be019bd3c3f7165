"""Missions: plans are valid walks, bad places and unreachable goals are clear errors, one tiny real
mission runs end to end with the truth filled in by the caller, and the eval/go front ends."""
from __future__ import annotations

import json

import networkx as nx
import pytest

from agent.cli import main
from agent.errors import BehavenavError
from agent.eval_missions import failure_cause, mission_jobs
from agent.missions import check_plan, resolve_plan, run_mission
from agent.ground_truth import behavioral_graph
from sim.floorplan import generate


@pytest.fixture(scope="module")
def building():
    plan = generate(5, 6)
    return plan, behavioral_graph(plan)


def test_planned_routes_are_walks_on_the_graph(building):
    _, g = building
    offices = [n for n, a in g.nodes(data=True) if a["kind"] == "office"]
    for goal in offices[1:]:
        plan = resolve_plan(g, goal, offices[0])
        assert plan[0][0] == offices[0] and plan[-1][2] == goal
        for (u, b, v), nxt in zip(plan, plan[1:] + [None]):
            assert g.edges[u, v]["behavior"] == b
            assert nxt is None or nxt[0] == v
        assert check_plan(g, plan, offices[0]) == plan


def test_unknown_places_and_broken_plans_are_clear_errors(building):
    _, g = building
    with pytest.raises(BehavenavError, match="unknown goal place 'O99'"):
        resolve_plan(g, "O99", "O1")
    with pytest.raises(BehavenavError, match="unknown start place"):
        resolve_plan(g, "O2", "nowhere")
    u, v, b = next(iter(g.edges(data="behavior")))
    with pytest.raises(BehavenavError, match="must be a walk"):
        check_plan(g, [(u, b, v)], v)
    wrong = "cf" if b != "cf" else "iol"
    with pytest.raises(BehavenavError, match="not an edge of the graph"):
        check_plan(g, [(u, wrong, v)], u)


def test_an_unreachable_goal_is_a_clear_error():
    g = nx.DiGraph()
    g.add_node("O1", kind="office")
    g.add_node("O2", kind="office")
    g.add_edge("O2", "O1", behavior="oio")
    with pytest.raises(BehavenavError, match="no route from O1 to O2"):
        resolve_plan(g, "O2", "O1")


def _two_names_graph(same_stop: bool) -> nx.DiGraph:
    """O6's picture written as L9 and L13 at the two door points of one stop; L13's office is nearer."""
    g = nx.DiGraph(same_picture=[["L9", "L13"]])
    for p in ("L1", "L9", "L13"):
        g.add_node(f"office-{p}", kind="office", landmark=p)
    g.add_node("door-L1-left", kind="point", doors={"L1": "left"})
    g.add_node("door-L9-right", kind="point", doors={"L9": "right"})
    g.add_node("door-L13-right", kind="point", doors={"L13": "right"})
    for u, b, v in [("office-L1", "ool", "door-L1-left"), ("door-L1-left", "cf", "door-L13-right"),
                    ("door-L13-right", "ior", "office-L13"), ("office-L13", "oor", "door-L13-right"),
                    ("door-L13-right", "cf", "door-L9-right"), ("door-L9-right", "ior", "office-L9")]:
        g.add_edge(u, v, behavior=b)
    g.edges["door-L13-right", "door-L9-right"]["same_stop"] = same_stop
    return g


def test_a_plan_may_end_at_the_other_name_of_its_office():
    """Two names of one picture on one side of a same_stop cf are one office: the plan to either ends
    at the nearer.  Paired by keys only (no same_stop), the names may be two offices: it does not."""
    g = _two_names_graph(same_stop=True)
    assert resolve_plan(g, "office-L9", "office-L1")[-1] == ("door-L13-right", "ior", "office-L13")
    assert resolve_plan(g, "office-L9", "office-L13") == []
    g = _two_names_graph(same_stop=False)
    assert resolve_plan(g, "office-L9", "office-L1")[-1] == ("door-L9-right", "ior", "office-L9")


def test_a_tiny_real_mission_runs_end_to_end(building):
    from sim.locate import office_start_pose
    from sim.world import World
    plan, g = building
    o = plan.offices[0].id
    first = next((u, b, v) for u, v, b in g.out_edges(o, data="behavior") if b in ("ool", "oor"))
    events = []
    with World(plan) as world:
        r = run_mission(world, g, [first], start_place=o, on_event=events.append, max_steps=300,
                        start_pose=office_start_pose(plan, o, 1))
    kinds = [e.kind for e in events]
    assert kinds[:2] == ["start", "end"] and set(kinds) <= {"start", "end", "relocalised", "replan"}
    assert r.activations and r.activations[0].steps == r.steps <= 300
    assert r.trajectory and len(r.trajectory) == r.steps + 1
    assert r.true_place is not None and r.success == (r.true_place == first[2])
    assert r.success or r.failure


def test_an_empty_plan_is_already_there(building):
    from sim.world import World
    plan, g = building
    with World(plan) as world:
        world.reset_robot(*plan.offices[0].rect.center, 0.0)
        r = run_mission(world, g, [], start_place="O1", memory=None)
    assert r.success and r.steps == 0 and r.true_place == "O1"


def test_picture_sides_come_from_the_tour_unless_given(building, monkeypatch):
    """The executor is told on which side of its door each picture hangs by a tour of this World, or
    by the caller (``{}``: nothing known, as on a learned graph)."""
    import agent.executor
    from sim.tour import picture_sides
    from sim.world import World
    seen = []

    class Spy(agent.executor.Executor):
        def __init__(self, *args, **kw):
            seen.append(kw["picture_sides"])
            super().__init__(*args, **kw)

    monkeypatch.setattr(agent.executor, "Executor", Spy)
    plan, g = building
    with World(plan) as world:
        world.reset_robot(*plan.offices[0].rect.center, 0.0)
        run_mission(world, g, [], start_place="O1")
        run_mission(world, g, [], start_place="O1", picture_sides={})
    assert seen == [picture_sides(plan), {}] and seen[0]


def test_mission_jobs_are_deterministic_and_between_two_offices():
    a, b = mission_jobs(2, 3, 0, 8), mission_jobs(2, 3, 0, 8)
    assert a == b and mission_jobs(2, 3, 1, 8) != a
    for job in a:
        for m in job["missions"]:
            assert m["start"] != m["goal"] and m["start"].startswith("O") and m["goal"].startswith("O")


def test_mission_jobs_of_the_val_split_use_validation_buildings_only():
    from sim.splits import split_of
    val, ev = mission_jobs(2, 1, 0, 8, "val"), mission_jobs(2, 1, 0, 8)
    assert {split_of(j["building"]) for j in val} == {"val"} and {split_of(j["building"]) for j in ev} == {"eval"}


def test_failure_causes_are_counted_without_place_names():
    assert failure_cause("timeout in ccr") == "timeout in ccr"
    assert failure_cause("believed at O16, really at EO15l") == "believed at, really at"
    assert failure_cause(None) is None


def test_eval_missions_writes_the_report(tmp_path, capsys):
    out = tmp_path / "m.json"
    rc = main(["eval", "missions", "--maps", "1", "--missions", "1", "--offices", "3", "--json", str(out), "--quiet"])
    assert rc == 0
    r = json.loads(out.read_text())
    assert r["missions"] == 1 and r["success"] in (0, 1)
    assert {"mean_activations", "failures", "mean_steps"} <= set(r)
    assert sum(r["failures"].values()) == 1 - r["success"]
    assert r["map_prior"] is False                 # switching by perception alone unless asked
    assert "success" in capsys.readouterr().out


def test_eval_missions_takes_the_map_prior_only_when_asked(capsys):
    from agent.cli import build_parser
    parse = build_parser(only="eval").parse_args
    assert parse(["eval", "missions"]).map_prior is False
    assert parse(["eval", "missions", "--map-prior"]).map_prior is True
    assert parse(["eval", "missions", "--no-map-prior"]).map_prior is False
    with pytest.raises(SystemExit):
        parse(["eval", "missions", "--map-prior", "--no-map-prior"])
    assert "not allowed with argument" in capsys.readouterr().err


def test_go_rejects_unknown_places_in_one_line(capsys):
    assert main(["go", "--seed", "5", "--offices", "6", "O1", "O77"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "O77" in err[0]
