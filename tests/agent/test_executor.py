"""The vision-only executor: structurally blind to the pose, stops by perception, never wanders forever."""
from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from agent.executor import Executor, group_activations, marks
from agent.observation import Body, Feedback, Observation

ROOT = Path(__file__).resolve().parents[2]


def _imports(path: Path) -> set[str]:
    mods = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            mods |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            mods.add(node.module)
    return mods


@pytest.mark.parametrize("name", ["agent/executor.py", "agent/observation.py"])
def test_executor_imports_nothing_from_sim(name):
    mods = _imports(ROOT / name)
    assert not [m for m in mods if m == "sim" or m.startswith("sim.")], mods


def test_executor_never_asks_for_a_pose():
    tree = ast.parse((ROOT / "agent/executor.py").read_text())
    names = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    assert not names & {"pose", "true_pose", "true_trajectory", "reset_robot", "place_type_at", "region_at"}


def test_group_activations_merges_runs_of_cf_only():
    plan = [("O1", "oor", "E1"), ("E1", "cf", "E2"), ("E2", "cf", "J1"), ("J1", "ccl", "C2"),
            ("C2", "cf", "E3"), ("E3", "iol", "O3")]
    groups = group_activations(plan)
    assert [len(g) for g in groups] == [1, 2, 1, 1, 1]
    assert [t for g in groups for t in g] == plan


class BlankBody:
    """A body in front of a featureless wall: the image never changes, whatever it is told."""

    def __init__(self) -> None:
        self.commands = 0

    def observe(self) -> Observation:
        return Observation(np.full((120, 160, 3), 128, np.uint8), np.full((120, 160), 128, np.uint8))

    def act(self, vx, vy, omega) -> Feedback:
        self.commands += 1
        return Feedback(True)


@pytest.fixture(scope="module")
def small():
    from agent.ground_truth import behavioral_graph
    from sim.floorplan import generate
    from sim.tour import build_memory
    plan = generate(5, 6)
    graph = behavioral_graph(plan)
    return plan, graph, build_memory(plan, graph)


def test_a_stuck_robot_reports_no_progress_and_stops(small):
    plan, graph, memory = small
    body = BlankBody()
    assert isinstance(body, Body)
    o = plan.offices[0].id
    route = [(o, b, v) for _, v, b in graph.out_edges(o, data="behavior") if b in ("ool", "oor")][:1]
    events = []
    res = Executor(body, graph, memory, on_event=events.append).run(route, o)
    assert not res.success and res.failure == f"no progress in {route[0][1]}"
    assert [e.kind for e in events] == ["start", "end"] and events[1].ended_by == "no progress"
    assert body.commands == res.steps < 200      # a few un-sticking manoeuvres, then it gives up
    assert "un-sticking" in events[1].detail


def test_the_mission_budget_bounds_every_mission(small):
    plan, graph, memory = small
    o = plan.offices[0].id
    route = [(o, b, v) for _, v, b in graph.out_edges(o, data="behavior") if b in ("ool", "oor")][:1]
    res = Executor(BlankBody(), graph, memory, max_steps=7).run(route, o)
    assert res.steps == 7 and res.failure.startswith("mission step budget spent")


def test_should_stop_interrupts_at_once(small):
    plan, graph, memory = small
    o = plan.offices[0].id
    route = [(o, b, v) for _, v, b in graph.out_edges(o, data="behavior") if b in ("ool", "oor")][:1]
    body = BlankBody()
    res = Executor(body, graph, memory, should_stop=lambda: body.commands >= 3).run(route, o)
    assert res.interrupted and res.failure == "stopped by the user" and res.steps == 3


class NoisyBody:
    """A body whose camera shows fresh noise every step: never still, never anywhere."""

    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)

    def observe(self) -> Observation:
        rgb = self.rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
        return Observation(rgb, rgb[:, :, 1].copy())

    def act(self, vx, vy, omega) -> Feedback:
        return Feedback(False)


def test_an_oo_still_in_the_office_after_a_while_turns_round_once(small):
    """The oo net can dither facing away from the door; after OO_TURN_STEPS with pd saying office it
    gets half a turn on the spot (once), then its step limit as before."""
    import types

    from agent.executor import OO_TURN_STEPS, STEP_LIMIT
    plan, graph, memory = small
    o = plan.offices[0].id
    route = [(o, b, v) for _, v, b in graph.out_edges(o, data="behavior") if b in ("ool", "oor")][:1]
    events = []
    pd = types.SimpleNamespace(predict=lambda gray: "office")
    res = Executor(NoisyBody(), graph, memory, pd=pd, on_event=events.append).run(route, o)
    turns = [e for e in events if e.kind == "relocalised"]
    assert len(turns) == 1 and "not out yet" in turns[0].detail and str(OO_TURN_STEPS) in turns[0].detail
    assert res.failure == f"timeout in {route[0][1]}" and res.steps == STEP_LIMIT["oo"]


class PoselessBody:
    """Observations come from a World, but the body holds no pose and offers none: only the two calls."""

    def __init__(self, world) -> None:
        self._observe = lambda: Observation(world.camera(), world.camera_gray())
        self._act = lambda vx, vy, om: Feedback(world.step(vx, vy, om).collided)

    def observe(self) -> Observation:
        return self._observe()

    def act(self, vx, vy, omega) -> Feedback:
        return self._act(vx, vy, omega)


def test_a_real_activation_runs_on_a_poseless_body_and_reports_events(small):
    from sim.locate import office_start_pose
    from sim.world import World
    plan, graph, memory = small
    o = plan.offices[0].id
    route = [(o, b, v) for _, v, b in graph.out_edges(o, data="behavior") if b in ("ool", "oor")][:1]
    events = []
    with World(plan) as world:
        world.reset_robot(*office_start_pose(plan, o, 0))
        start = world.pose()
        res = Executor(PoselessBody(world), graph, memory, on_event=events.append, max_steps=300).run(route, o)
        moved = np.hypot(world.pose()[0] - start[0], world.pose()[1] - start[1])
    assert [e.kind for e in events] == ["start", "end"]
    assert events[0].behavior == route[0][1] and events[1].steps == res.steps > 0
    assert events[1].ended_by and events[1].ok == (res.failure is None)
    assert moved > 0.5                      # the learned behavior drove the world's robot


def test_entrances_are_marked_by_the_pictures_of_their_doors(small):
    plan, graph, _ = small
    ent = next(n for n, a in graph.nodes(data=True) if a.get("kind") == "point" and a.get("doors"))
    assert marks(graph, ent) == set(graph.nodes[ent]["doors"])
    o = plan.offices[0].id
    assert marks(graph, o) == {o}
    g = graph.copy()
    key = sorted(g.nodes[ent]["doors"])[0]
    g.graph["same_picture"] = [[key, "L99"]]                 # one picture under two names
    assert marks(g, ent) == set(g.nodes[ent]["doors"]) | {"L99"}
    other = next(p.id for p in plan.offices if p.id != key)
    assert marks(g, other) == {other} and "same_picture" not in graph.graph


# ------------------------------------------------------------------ cf stop rules on a toy corridor
def _toy_rule(door_x: float, after: str | None, map_prior: bool = True):
    """A cf run from corridor place A (x=0) to the entrance of office O2 at ``door_x`` on a bare graph."""
    import types

    import networkx as nx

    from agent.executor import _StopRule
    g = nx.DiGraph()
    g.add_node("E0", kind="point", x=-4.0, y=0.0, heading=0.0, direction="r", doors=["O0"], corridor="C1")
    g.add_node("A", kind="point", x=0.0, y=0.0, heading=0.0, direction="r", corridor="C1")
    g.add_node("E2", kind="point", x=door_x, y=0.0, heading=0.0, direction="r", doors=["O2"], corridor="C1")
    g.add_node("O2", kind="office")
    g.add_edge("A", "E2", behavior="cf")
    g.add_edge("E2", "O2", behavior="iol")
    ex = types.SimpleNamespace(graph=g, senses=types.SimpleNamespace(cols=10), picture_sides={}, map_prior=map_prior, overshoot=True)
    return _StopRule(ex, [("A", "cf", "E2")], after=after)


def _drive(rule, percepts, step_m: float = 0.05):
    """Feed percepts (a function of the travelled metres) until the rule stops; (metres, why) or None."""
    from agent.executor import Odometry
    odo = Odometry()
    for _ in range(2000):
        verdict = rule.update(percepts(odo.distance), odo)
        if verdict is not None:
            return odo.distance, verdict[1]
        odo.add(step_m / 0.1, 0.0, 0.0)
    return None


def _nothing(d):
    from agent.executor import Percept
    return Percept("corridor", None, 0.0, None)


def test_cf_that_never_recognises_its_picture_stops_by_the_maps_length():
    from agent.executor import CF_DOOR_BEFORE_M, CF_OVERSHOOT_M, CF_START_AHEAD_M
    at, why = _drive(_toy_rule(10.0, "ool"), _nothing)
    assert why.startswith("odometry: past the expected place")
    assert at == pytest.approx(10.0 - CF_START_AHEAD_M["ool"] - CF_DOOR_BEFORE_M + CF_OVERSHOOT_M, abs=0.06)
    assert _drive(_toy_rule(10.0, None), _nothing) is None      # no prior (e.g. after a re-plan): no such stop
    assert _drive(_toy_rule(10.0, "ool", map_prior=False), _nothing) is None   # perception alone


def test_cf_to_a_door_too_near_to_see_its_picture_stops_by_odometry():
    at, why = _drive(_toy_rule(3.0, "oor"), _nothing)
    assert why.startswith("odometry: the door is near") and at == pytest.approx(3.0 - 1.4 - 1.0, abs=0.06)


def test_a_picture_trigger_far_before_the_expected_place_is_ignored():
    from agent.executor import Percept

    def seen(d):   # the target's picture at the image side twice: 2-3 m (a neighbour's view) and 7-8 m
        return Percept("corridor", "O2", 9.0, 0) if 2.0 <= d < 3.0 or 7.0 <= d < 8.0 else _nothing(d)
    at, why = _drive(_toy_rule(10.0, "ool"), seen)
    assert why == "landmark O2 at the image side" and at > 7.0


def test_a_recognition_drop_out_in_mid_image_is_not_the_picture_leaving_the_view():
    from agent.executor import Percept

    def mid(d):    # recognised in the middle of the image, then lost: not "left the view"
        return Percept("corridor", "O2", 9.0, 5) if 1.0 <= d < 1.5 else _nothing(d)

    def side(d):   # moving out to near the image side, then lost: it left the view
        return Percept("corridor", "O2", 9.0, 5 if d < 1.25 else 7) if 1.0 <= d < 1.5 else _nothing(d)

    def far(d):    # near the side all along (far down the corridor, standing still in the image), then lost
        return Percept("corridor", "O2", 9.0, 7) if 1.0 <= d < 1.5 else _nothing(d)
    assert _drive(_toy_rule(10.0, None), mid) is None
    assert _drive(_toy_rule(10.0, None), far) is None
    at, why = _drive(_toy_rule(10.0, None), side)
    assert why == "landmark left the view" and 1.5 < at < 2.6


def test_another_picture_just_where_the_target_was_means_the_target_was_misrecognised():
    """O2 seen for a few frames at column 2, then O7 at the same place: that was O7's picture all along
    (a design confusion), so the run goes on; the same O2 frames followed by nothing left the view."""
    from agent.executor import Percept

    def swapped(d):
        if 1.0 <= d < 1.3:
            return Percept("corridor", "O2", 9.0, 2)
        if 1.3 <= d < 2.0:
            return Percept("corridor", "O7", 9.0, 2 if d < 1.6 else 1)
        return _nothing(d)

    def gone(d):
        return Percept("corridor", "O2", 9.0, 3 if d < 1.15 else 2) if 1.0 <= d < 1.3 else _nothing(d)
    assert _drive(_toy_rule(10.0, None), swapped) is None
    at, why = _drive(_toy_rule(10.0, None), gone)
    assert why == "landmark left the view"


def test_pictures_of_doors_behind_the_start_seen_ahead_after_oo_mean_the_robot_faces_the_wrong_way():
    from agent.executor import Odometry, Percept
    rule = _toy_rule(10.0, "ool")
    assert rule.behind == {"O0"}
    odo = Odometry()
    for _ in range(6):
        rule.update(Percept("corridor", "O0", 9.0, 5), odo)
        odo.add(0.5, 0.0, 0.0)
    assert rule.wrong_way
    rule.turned_around(odo, "ool")             # half a turn: now 1.4 m + twice the 0.3 m driven before A
    assert not rule.wrong_way and not rule.behind
    assert rule.aim == pytest.approx(10.0 + 1.4 + 2 * 0.3 - 1.0)
    assert not _toy_rule(10.0, "chl").behind   # only an oo can have left the wrong way
    assert not _toy_rule(10.0, "ool", map_prior=False).behind


def test_without_positions_the_places_behind_come_from_the_graph():
    """An office O1 with entrances Er (right) and El (left); from El the corridor runs on past a facing
    door P1 (O5), an entrance P2 (O7) and a junction J.  A robot that left O1 to Er but faces the other
    way sees O7's picture and J's ahead; P1's hangs beside El, so it proves nothing."""
    import types

    import networkx as nx

    from agent.executor import _StopRule, behind_by_graph
    g = nx.DiGraph()
    g.add_node("O1", kind="office")
    for n, doors in (("Er", ["O1"]), ("El", ["O1"]), ("P1", ["O5"]), ("P2", ["O7"]), ("N", ["O9"])):
        g.add_node(n, kind="point", doors=doors)
    g.add_node("J", kind="junction")
    g.add_edge("O1", "Er", behavior="oor")
    g.add_edge("O1", "El", behavior="ool")
    for u, v in (("El", "P1"), ("P1", "P2"), ("P2", "J"), ("Er", "N")):
        g.add_edge(u, v, behavior="cf")
    assert behind_by_graph(g, "O1", "Er") == {"O7", "J"}
    assert behind_by_graph(g, "O1", "El") == set()           # N is a door one step from Er: left out
    ex = types.SimpleNamespace(graph=g, senses=types.SimpleNamespace(cols=10), picture_sides={}, map_prior=False, overshoot=True)
    rule = _StopRule(ex, [("Er", "cf", "N")], after="oor", origin="O1")
    assert rule.behind == {"O7", "J"}
    assert not _StopRule(ex, [("Er", "cf", "N")], after="oor").behind       # no origin known: no check


def test_stuck_at_the_dead_end_behind_the_office_just_left_means_the_oo_turned_the_wrong_way():
    """O1's left way out (El) ends at a dead end with no place on it; the cf from Er, stuck before
    recognising any picture of its run, must have gone that way.  Not once a picture of the run was seen,
    not when both ways go on, not after any other behavior."""
    import types

    import networkx as nx

    from agent.executor import LM_NEED, Odometry, Percept, _StopRule, dead_end_behind
    g = nx.DiGraph()
    g.add_node("O1", kind="office")
    for n, doors in (("Er", ["O1"]), ("El", ["O1"]), ("N", ["O9"]), ("M", ["O8"])):
        g.add_node(n, kind="point", doors=doors)
    g.add_node("O9", kind="office")
    g.add_edge("O1", "Er", behavior="oor")
    g.add_edge("O1", "El", behavior="ool")
    g.add_edge("Er", "N", behavior="cf")
    g.add_edge("N", "O9", behavior="ior")
    g.add_edge("M", "El", behavior="cf")       # the way back from the dead end passes El: no cf out of El
    g.add_node("J", kind="junction")
    g.add_edge("N", "J", behavior="cf")        # the right way goes on to a junction
    assert dead_end_behind(g, "O1", "Er") and not dead_end_behind(g, "O1", "El")
    ex = types.SimpleNamespace(graph=g, senses=types.SimpleNamespace(cols=10), picture_sides={}, map_prior=False, overshoot=True)

    def rule(after="oor"):
        return _StopRule(ex, [("Er", "cf", "N")], after=after, origin="O1")
    odo = Odometry()
    r = rule()
    for _ in range(10):                        # the own office's picture proves nothing
        r.update(Percept("corridor", "O1", 9.0, 5), odo)
    assert r.stuck_wrong_way()
    r.turned_around(odo, "oor")
    assert not r.stuck_wrong_way()             # once per run
    r = rule()
    for _ in range(LM_NEED):                   # the target's picture seen: it went the right way
        r.update(Percept("corridor", "O9", 9.0, 5), odo)
    assert not r.stuck_wrong_way()
    assert not rule(after="chl").stuck_wrong_way()
    g.add_edge("El", "M", behavior="cf")       # both ways go on
    assert not rule().stuck_wrong_way()



def _one_corridor(end: str = "dead end"):
    """Corridor c: going r, Cr -> E1r -> E2r -> (a dead end or hall H); going l, E2l -> E1l -> junction J."""
    import networkx as nx
    g = nx.DiGraph()
    g.add_node("Cr", kind="point", corridor="c", direction="r")
    for n, d, o in (("E1r", "r", "O1"), ("E2r", "r", "O2"), ("E1l", "l", "O1"), ("E2l", "l", "O2")):
        g.add_node(n, kind="point", corridor="c", direction=d, doors=[o])
        g.add_node(o, kind="office")
        g.add_edge(n, o, behavior="ior" if d == "r" else "iol")
    g.add_node("J", kind="junction")
    g.add_node("H", kind="hall")
    for u, v in (("Cr", "E1r"), ("E1r", "E2r"), ("E2l", "E1l"), ("E1l", "J")) + ((("E2r", "H"),) if end == "hall" else ()):
        g.add_edge(u, v, behavior="cf")
    return g


def test_the_way_back_to_an_entrance_driven_past_runs_to_its_twin():
    """Past the last door the corridor ends; turned round there, the robot is before the first place of
    the other direction, and the same doors are entered from the other side."""
    from agent.executor import corridor_end, run_back_to, twin
    g = _one_corridor()
    assert twin(g, "E2r") == "E2l" and twin(g, "E1l") == "E1r" and twin(g, "Cr") is None
    assert corridor_end(g, "E1r") == "dead end" and corridor_end(g, "E2r") == "dead end"
    assert corridor_end(g, "E1l") == "junction"
    assert corridor_end(_one_corridor("hall"), "E1r") == "hall"
    assert run_back_to(g, "E2r") == [("E2l", "cf", "E2l")]
    assert run_back_to(g, "E1r") == [("E2l", "cf", "E1l")]
    g.nodes["E1r"].pop("corridor")             # doors listed but no corridor: nothing to match
    assert run_back_to(g, "E1r") is None


def test_on_a_learned_graph_the_twin_has_the_same_doors_on_the_other_side():
    """A learned graph has no corridors: the twin is the point with the entrance's offices on the other
    side, none on the same side; a facing pair learned as one point (B) one way and two (A, C) the
    other has a twin for each office."""
    import networkx as nx

    from agent.executor import run_back_to, twin
    g = nx.DiGraph()
    for n, doors in (("A", {"L1": "right"}), ("B", {"L1": "left", "L2": "right"}), ("C", {"L2": "left"}),
                     ("D", {"L3": "left"}), ("E", {"L1": "right", "L2": "right"}), ("S", {})):
        g.add_node(n, kind="point", doors=doors)
    g.add_edge("S", "A", behavior="cf")
    g.add_edge("B", "C", behavior="cf")
    g.add_node("office-L2", kind="office", landmark="L2")
    assert twin(g, "A") == "B" and twin(g, "C") == "B"
    assert twin(g, "B", "L1") == "A" and twin(g, "B", "L2") == "C" and twin(g, "B", "office-L2") == "C"
    assert twin(g, "D") is None and twin(g, "S") is None and twin(g, "B", "L3") is None
    assert "E" not in {twin(g, n) for n in "ABC"}       # L1 on the right but L2 too: not the other side
    assert run_back_to(g, "B", "L1") == [("S", "cf", "A")]
    assert run_back_to(g, "A") == [("B", "cf", "B")]
    g.add_node("F", kind="point", doors={"L4": "up"})      # a side that is neither: no twin, no error
    assert twin(g, "F") is None and twin(g, "F", "L4") is None


def test_driven_past_an_entrance_the_robot_enters_from_the_twin_even_without_its_io_edge():
    """The twin's io may be missing from a learned graph (never run there): the office is entered
    towards the side where the twin has its picture.  No side known, or an edge that is no io: no
    way back."""
    import types

    import networkx as nx

    from agent.executor import Executor, enter_from
    g = nx.DiGraph()
    for n, doors in (("S", {}), ("A", {"L1": "right"}), ("B", {"L1": "left"}), ("T", {})):
        g.add_node(n, kind="point", doors=doors)
    g.add_node("office-L1", kind="office", landmark="L1")
    g.add_edge("S", "A", behavior="cf")
    g.add_edge("A", "office-L1", behavior="ior")
    g.add_edge("T", "B", behavior="cf")
    events = []
    ex = types.SimpleNamespace(graph=g, on_event=events.append)
    todo = [[("A", "ior", "office-L1")], [("office-L1", "oor", "A")]]
    assert Executor._back_to(ex, [("S", "cf", "A")], todo, 3) == [
        [("T", "cf", "B")], [("B", "iol", "office-L1")], [("office-L1", "oor", "A")]]
    assert events and events[-1].kind == "replan"
    g.add_edge("B", "office-L1", behavior="iol")                  # the graph's own edge is used as before
    assert enter_from(g, "B", "office-L1") == ("B", "iol", "office-L1")
    g.remove_edge("B", "office-L1")
    g.nodes["B"]["doors"] = {"L1": "left", "L2": "right"}
    g.nodes["office-L1"].pop("landmark")                          # which picture is the office's: not known
    assert enter_from(g, "B", "office-L1") is None
    assert Executor._back_to(ex, [("S", "cf", "A")], todo, 3) is None


def test_a_cf_stuck_at_the_dead_end_or_in_the_hall_past_its_target_drove_past_it():
    """Stuck after some travel, the target's picture never recognised, where the corridor goes on past
    the target to a dead end (or a T junction's wall): overshot.  Not before OVERSHOOT_MIN_M, not once
    the target was seen.  Where it goes on across a junction: once past that junction's picture.  Into
    the hall at the end, after the corridor: overshot."""
    import types

    from agent.executor import LM_NEED, OVERSHOOT_MIN_M, Executor, Odometry, Percept, _StopRule
    g = _one_corridor()
    ex = types.SimpleNamespace(graph=g, senses=types.SimpleNamespace(cols=10), picture_sides={}, map_prior=False,
                               overshoot=True)
    far, near = Odometry(distance=OVERSHOOT_MIN_M + 1), Odometry(distance=OVERSHOOT_MIN_M - 1)
    r = _StopRule(ex, [("Cr", "cf", "E1r")])
    assert r.stuck_overshot(far) and not r.stuck_overshot(near)
    for _ in range(LM_NEED):
        r.update(Percept("corridor", "O1", 9.0, 5), far)
    assert not r.stuck_overshot(far)
    assert _StopRule(ex, [("E2l", "cf", "E1l")]).stuck_overshot(far)    # a T past E1l: its wall as a dead end
    g.add_node("K", kind="point")
    g.add_edge("J", "K", behavior="ccc")       # the corridor goes on across J
    r = _StopRule(ex, [("E2l", "cf", "E1l")])
    assert not r.stuck_overshot(far)
    for col in (5, 7, 8, 9, 9):                # J's own picture, on the right-hand wall, passes at the side
        r.update(Percept("corridor", "J", 9.0, col), far)
    assert not r.overshot                      # ... and the robot is not yet past J
    r.update(Percept("corridor", None, 0.0, None), Odometry(distance=far.distance + 3))
    assert r.overshot
    ex.overshoot = False
    assert not _StopRule(ex, [("Cr", "cf", "E1r")]).stuck_overshot(far)
    ex.overshoot, ex.graph = True, _one_corridor("hall")
    r = _StopRule(ex, [("Cr", "cf", "E1r")])
    for _ in range(5):                          # still in the hall it came from: not past anything
        r.update(Percept("hall", None, 0.0, None), far)
    assert not r.overshot
    for pt in ["corridor"] * 5 + ["hall"] * 4:
        r.update(Percept(pt, None, 0.0, None), far)
    assert r.overshot
    # the executor then goes back: to E1r's twin, and into O1 from the other side
    events = []
    me = types.SimpleNamespace(graph=g, on_event=events.append)
    rest = [[("E1r", "ior", "O1")], [("O1", "oor", "E1r")]]
    assert Executor._back_to(me, [("Cr", "cf", "E1r")], rest, 3) == [
        [("E2l", "cf", "E1l")], [("E1l", "iol", "O1")], [("O1", "oor", "E1r")]]
    assert events[-1].kind == "replan" and "<E1l | iol | O1>" in events[-1].detail
    assert Executor._back_to(me, [("Cr", "cf", "E1r")], [[("E1r", "cf", "E2r")]], 3) is None    # no io there


def test_io_ends_in_the_office_after_driving_on_or_once_the_net_has_stopped():
    """io is done once pd says office (turned towards the door) and the robot drove IO_AFTER_M on, or,
    in a shallow office, stopped there for IO_STILL_STEPS; stopping in the corridor is not an arrival."""
    import math
    import types

    import networkx as nx

    from agent.executor import IO_AFTER_M, IO_STILL_STEPS, Odometry, Percept, _StopRule
    g = nx.DiGraph()
    g.add_node("E2", kind="point", doors=["O2"])
    g.add_node("O2", kind="office")
    g.add_edge("E2", "O2", behavior="iol")
    ex = types.SimpleNamespace(graph=g, senses=types.SimpleNamespace(cols=10), picture_sides={}, map_prior=True, overshoot=True)

    def run(place_type: str, speeds: list[float], first: str | None = None):
        rule, odo = _StopRule(ex, [("E2", "iol", "O2")]), Odometry()
        odo.yaw = math.pi / 2                                     # turned left, towards the door
        for k, v in enumerate(speeds):
            seen = first if first is not None and k < 5 else place_type
            verdict = rule.update(Percept(seen, None, 0.0, None), odo)
            if verdict is not None:
                return k, verdict[1]
            odo.add(v, 0.0, 0.0)
        return None
    k, why = run("office", [0.5] * 100)                           # 5 cm a step
    assert why == "pd office" and k * 0.05 == pytest.approx(IO_AFTER_M + 0.15, abs=0.11)
    k, why = run("office", [0.5] * 8 + [0.0] * 40)              # 0.4 m in, then the net stops
    assert why == "pd office, stopped there" and k == 8 + IO_STILL_STEPS
    assert run("corridor", [0.5] * 8 + [0.0] * 40) is None
    assert run("office", [0.5] * 8 + [0.0] * 40, first="hall") is None   # a hall's wall, not an office


def test_a_target_picture_that_passed_while_leaving_the_office_stops_the_cf_at_once():
    """Without the map prior: the oo saw the target's picture steadily and last at the image side of its
    door (right for an ior door), so the door is beside the start: the cf stops after CF_CARRY_M.  Seen
    last on the other side (the oo turned the wrong way) or in mid-image, it does not count."""
    import types

    import networkx as nx

    from agent.executor import CF_CARRY_M, Percept, _StopRule

    def oo_log(column):     # O2's picture in mid-image, then at ``column`` for its last two frames
        return [(0.1 * k, Percept("corridor", "O2", 9.0, 5 if k < 6 else column)) for k in range(8)] + \
               [(0.9, Percept("corridor", None, 0.0, None))]
    g = nx.DiGraph()
    g.add_node("A", kind="point", direction="r")
    g.add_node("E2", kind="point", direction="r", doors=["O2"])
    g.add_node("O2", kind="office")
    g.add_edge("A", "E2", behavior="cf")
    g.add_edge("E2", "O2", behavior="ior")
    ex = types.SimpleNamespace(graph=g, senses=types.SimpleNamespace(cols=10), picture_sides={}, map_prior=False, overshoot=True)
    near = _StopRule(ex, [("A", "cf", "E2")], after="oor", before=(oo_log(9), 1.0))
    assert near.trigger == (pytest.approx(max(0.0, CF_CARRY_M[None] - 0.3)), "landmark O2 passed while leaving the office")
    at, why = _drive(near, _nothing)
    assert why.endswith("passed while leaving the office") and at <= CF_CARRY_M[None] + 0.05
    for column in (0, 5):                       # left the view on the wrong side, or never reached the side
        assert _StopRule(ex, [("A", "cf", "E2")], after="oor", before=(oo_log(column), 1.0)).trigger is None
    assert _StopRule(ex, [("A", "cf", "E2")], after="oor").trigger is None     # nothing seen before
    g.add_node("B", kind="point", direction="r")              # two places on: seen from afar, not beside
    g.add_edge("B", "A", behavior="cf")
    assert _StopRule(ex, [("B", "cf", "A"), ("A", "cf", "E2")], after="oor", before=(oo_log(9), 1.0)).trigger is None


def _split_doors():
    """A learned corridor: A -cf-> P1 (L1's door) -cf, same_stop-> P2 (L2's, whose picture passed first)."""
    import networkx as nx
    g = nx.DiGraph()
    for n, doors in (("A", {"L0": "left"}), ("P1", {"L1": "right"}), ("P2", {"L2": "left"})):
        g.add_node(n, kind="point", doors=doors)
    g.add_node("office-L2", kind="office", landmark="L2")
    g.add_edge("A", "P1", behavior="cf")
    g.add_edge("P1", "P2", behavior="cf", same_stop=True)
    g.add_edge("P2", "office-L2", behavior="iol")
    return g


def test_a_cf_between_doors_that_share_a_stop_ends_where_it_starts(small):
    """The explorer found two doors at one stop (split into door order): the cf from the first to the
    second drives nothing; the io after it runs from where the robot stands."""
    from agent.executor import same_stop
    g = _split_doors()
    body = BlankBody()
    events = []
    res = Executor(body, g, small[2], on_event=events.append).run([("P1", "cf", "P2")], "P1")
    assert res.success and res.steps == 0 and body.commands == 0
    assert [e.ended_by for e in events if e.kind == "end"] == ["same stop: already there"]
    assert same_stop(g, ("P1", "cf", "P2")) and not same_stop(g, ("A", "cf", "P1"))


def test_a_run_to_the_second_of_two_doors_at_one_stop_may_stop_at_either_picture():
    import types

    from agent.executor import _StopRule
    g = _split_doors()
    ex = types.SimpleNamespace(graph=g, senses=types.SimpleNamespace(cols=10), picture_sides={}, map_prior=False,
                               overshoot=True)
    assert _StopRule(ex, [("A", "cf", "P1"), ("P1", "cf", "P2")]).targets == {"L1", "L2"}
    assert _StopRule(ex, [("A", "cf", "P1")]).targets == {"L1"}


def test_a_learned_door_point_says_how_far_on_to_go_after_its_picture():
    """A learned door point has no direction and the tour said nothing (``picture_sides`` empty): the
    run went on CF_EDGE_AFTER_M after the picture reached the image side whatever the door, and the
    io started about 2 m before a door whose picture hangs before it.  Exploration writes where
    each picture hangs (``picture_past``), and the run goes on as the tour's would."""
    import types

    import networkx as nx

    from agent.executor import CF_BEFORE_DOOR_M, CF_EDGE_AFTER_M, CF_PAST_DOOR_M, _StopRule
    g = nx.DiGraph()
    g.add_node("start-1", kind="point")
    g.add_node("door-L2-left", kind="point", doors={"L2": "left", "L9": "right"},
               picture_past={"L2": False, "L9": True})
    g.add_node("office-L2", kind="office", landmark="L2")
    g.add_edge("start-1", "door-L2-left", behavior="cf")
    g.add_edge("door-L2-left", "office-L2", behavior="iol")
    ex = types.SimpleNamespace(graph=g, senses=types.SimpleNamespace(cols=10), picture_sides={}, map_prior=False,
                               overshoot=True)
    rule = _StopRule(ex, [("start-1", "cf", "door-L2-left")])
    assert rule._edge_after("L2") == CF_BEFORE_DOOR_M
    assert rule._edge_after("L9") == CF_PAST_DOOR_M
    assert rule._edge_after("L5") == CF_EDGE_AFTER_M                  # not learned: as before
    del g.nodes["door-L2-left"]["picture_past"]
    assert _StopRule(ex, [("start-1", "cf", "door-L2-left")])._edge_after("L2") == CF_EDGE_AFTER_M
