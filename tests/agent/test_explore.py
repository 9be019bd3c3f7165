"""Exploration: the passing-picture tracker, the rules for what to try next, and a few real activations."""
import ast
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from agent.explore import AHEAD_REGIONS, Explorer, Look, Tracker, region_box
from agent.graph import check_graph

RGB = np.zeros((120, 160, 3), np.uint8)


def _look(col, size=2, place=None):
    return Look("corridor", None if col is None else 30 + col, col, 0.9 if col is not None else 0.1,
                size if col is not None else 0, [], place, RGB, None if col is None else 30 + col)


def _feed(cols, sizes=None):
    t = Tracker(10)
    sizes = sizes or [2] * len(cols)
    out = []
    for k, (c, s) in enumerate(zip(cols, sizes)):
        got = t.update(_look(c, s), k)
        if got is not None:
            out.append((k, got.side))
    return out


def _benchmark(name: str):
    """A script of benchmarks/ as a module (they are not a package)."""
    import importlib.util
    path = Path(__file__).resolve().parents[2] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_tracker_says_where_a_picture_leaves_the_view():
    assert _feed([6, 7, 7, 8]) == [(3, "right")]
    assert _feed([4, 3, 2, 1]) == [(3, "left")]
    assert _feed([5, 6, None, None, 4]) == []          # lost in the middle of the image: not passed
    assert _feed([6, 9]) == []                          # too short a track


def test_a_big_picture_ahead_counts_only_when_approached():
    grow = [1, 1, 2, 2, 3, 3, 4, 5, AHEAD_REGIONS]
    assert _feed([5] * len(grow), grow) == [(len(grow) - 1, "ahead")]
    assert _feed([5] * 9, [AHEAD_REGIONS] * 9) == []    # faced from the start (a lost robot at a wall)


def test_region_box_covers_the_region():
    assert region_box(0, 8, 10) == (0, 0, 16, 15)
    assert region_box(79, 8, 10) == (144, 105, 160, 120)


def test_explorer_cannot_read_the_pose():
    """The explorer module imports nothing from the simulator: it only ever holds a Body."""
    tree = ast.parse(Path(__file__).resolve().parents[2].joinpath("agent", "explore.py").read_text())
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not any(m and m.split(".")[0] == "sim" for m in mods)


class _NoBody:
    def observe(self):
        raise AssertionError("not used")

    def act(self, vx, vy, omega):
        raise AssertionError("not used")


@pytest.fixture(scope="module")
def explorer():
    return Explorer(_NoBody())


def test_offices_are_entered_only_from_a_door_reached_by_cf(explorer):
    rec = explorer.rec
    a = rec.door({"L1": "right"})
    b = rec.door({"L2": "left"})
    rec.add(a, "cf", b)
    rec.add(rec.place("office-L1", "office", landmark="L1"), "oor", a)
    explorer.tries.clear()
    todo = set(explorer._todo())
    assert (b, "iol") in todo and (a, "ior") in todo and ("office-L1", "ool") in todo
    explorer.impossible |= {("office-L1", "ool"), (a, "cf"), (b, "cf")}
    plan, item = explorer._next(a, arrived_by="oor")     # just left office-L1: past its door, so not ior
    assert item == (b, "iol") and plan == [(a, "cf", b)]
    plan, item = explorer._next(b, arrived_by="cf")
    assert item == (b, "iol") and plan == []


def test_a_few_real_activations(tmp_path):
    """Explore a small building for three activations: the graph is a behavioral graph, the budget stops
    it, and every command went through the body (the step count is the body's)."""
    import torch
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.locate import office_start_pose
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(1000000, 4)
    world = World(plan)
    try:
        world.reset_robot(*office_start_pose(plan, "O1", 0))
        body = SimBody(world)
        res = Explorer(body, max_activations=3).run()
        assert res.stopped_by in ("activation budget", "lost")
        assert res.activations >= 3 or res.stopped_by == "lost"
        assert res.steps == len(body.true_trajectory()) - 1
        check_graph(res.graph)
        start = "office-start" if "office-start" in res.graph else "office-L1"     # L1: its picture was met
        first = sorted(res.graph.out_edges(start, data="behavior"))
        assert first and first[0][2] in ("ool", "oor")
        side = "left" if first[0][2] == "ool" else "right"
        assert res.graph.nodes[first[0][1]]["doors"] == {start[len("office-"):]: side}
        if len(res.memory):
            mem = res.memory.save(tmp_path / "m.npz")
            assert mem.exists()
    finally:
        world.close()


@pytest.mark.parametrize("argv, words", [
    (["--seed", "3", "--offices", "0"], "--offices must be"),
    (["--seed", "3", "--offices", "4", "--start", "O9"], "not an office of this building"),
    (["--seed", "3", "--max-steps", "0"], "--max-steps must be >= 1"),
])
def test_cli_errors_are_one_line(argv, words, capsys):
    from agent.cli import main
    assert main(["explore", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err and "Traceback" not in err


class _LogBody:
    """Records every command; sees a blank frame."""

    def __init__(self):
        self.commands = []

    def observe(self):
        from agent.observation import Observation
        return Observation(RGB, np.zeros((120, 160), np.uint8))

    def act(self, vx, vy, omega):
        from agent.observation import Feedback
        self.commands.append((vx, vy, omega))
        return Feedback(collided=False)


class _Ahead:
    def act(self, gray):
        return 0.5, 0.0, 0.0


def test_after_a_door_the_cf_goes_on_and_the_look_comes_back_to_where_it_stood():
    """A door's picture passed: the cf goes on DOOR_ON_M (the door is then where io starts); the look
    at the picture then goes only the rest of the way to abeam of it and returns to the same spot."""
    from agent.explore import CONTROL_DT, DOOR_ON_M, LOOK_AHEAD_M
    body = _LogBody()
    ex = Explorer(body)
    ex.driven_on = ex._cf_on(_Ahead(), DOOR_ON_M)
    assert ex.driven_on == pytest.approx(DOOR_ON_M, abs=0.05) and ex.steps == len(body.commands)
    on = len(body.commands)
    ex._look_at("left")
    forward = [vx * CONTROL_DT for vx, _, om in body.commands[on:] if om == 0.0]
    assert max(np.cumsum(forward)) == pytest.approx(LOOK_AHEAD_M - DOOR_ON_M, abs=0.06)
    assert sum(forward) == pytest.approx(0.0, abs=1e-9)


def test_a_cf_right_after_an_oo_backs_up_first_and_only_then():
    """After an oo the robot stands past pictures close ahead at the side, which a cf from there
    never sees pass: it backs BACK_AFTER_OO_M along the corridor first (a straight move backwards,
    no turn).  After a cf it sets off at once."""
    from agent.explore import BACK_AFTER_OO_M, CONTROL_DT, LOOK_SPEED
    n = round(BACK_AFTER_OO_M / (LOOK_SPEED * CONTROL_DT))
    for came_by, backs in (("oor", n), ("cf", 0)):
        body = _LogBody()
        ex = Explorer(body)
        here = ex.rec.door({"L1": "left"})
        ex.came_by = came_by
        ex._try(here, "cf")                   # blank frames: the cf stops as a dead end, nothing recorded
        lead = next(k for k, c in enumerate(body.commands) if c != (-LOOK_SPEED, 0.0, 0.0))
        assert lead == backs and len(body.commands) > backs
        assert ex.cf_m == [] and (here, "cf") in ex.impossible


def test_a_cf_after_an_oo_is_measured_from_where_it_began_after_backing_up(monkeypatch):
    """The cf after an oo backs BACK_AFTER_OO_M first, to about its door; its length counts from there,
    as a cf from a stop at a door point does, so that the two compare (SKIPPED_DOOR)."""
    from agent.explore import BACK_AFTER_OO_M, CfEnd, Sighting
    ex = Explorer(_LogBody())
    here = ex.rec.door({"L1": "left"})
    monkeypatch.setattr(ex, "_open_cf", lambda ignore=frozenset(), lost=False: CfEnd(
        "door", [Sighting("right", [(RGB, 30)], Counter({"L2": 3}))], 20, 1.0))
    monkeypatch.setattr(ex, "_node_of", lambda end, survey=False: ex.rec.door({"L2": "right"}))
    ex.came_by = "oor"
    ex._try(here, "cf")
    assert ex.cf_m == [(here, "door-L2-right", 1.0)] and 1.0 < BACK_AFTER_OO_M


def test_a_start_picture_passing_far_into_the_cf_is_another_picture(monkeypatch):
    """A cf ignores its start's own pictures, which pass within its first metre; one named as the
    start's that passes MARK_PASS_M or more on is another picture taken for it: the cf ends there
    and the sighting is to be written as new (``fresh``)."""
    from agent.explore import MARK_PASS_M, Sighting, Tracker
    class _Moving(_LogBody):                  # frames that change: the cf makes progress
        def observe(self):
            from agent.observation import Observation
            gray = np.random.default_rng(len(self.commands)).integers(0, 255, (120, 160), dtype=np.uint8)
            return Observation(RGB, gray)

    for at_m, ends in ((0.5, False), (MARK_PASS_M + 0.1, True)):
        ex = Explorer(_Moving())
        monkeypatch.setattr(ex, "_behavior", lambda name: _Ahead())           # 0.05 m a step
        monkeypatch.setattr(ex, "_cf_on", lambda beh, metres, log=None: metres)
        monkeypatch.setattr(ex, "_facing", lambda look, side: [])
        monkeypatch.setattr(ex.eyes, "look", lambda obs: _look(None))
        at = round(at_m / 0.05)
        monkeypatch.setattr(Tracker, "update", lambda self, look, step, at=at: (
            Sighting("left", votes=Counter({"L1": 3})) if step == at else None))
        end = ex._open_cf({"L1"})
        if ends:
            assert end.kind == "door" and end.sightings[0].fresh and end.steps == at
        else:
            assert end.kind == "timeout"         # passed unnoticed: on to the cf's step limit


def test_the_hall_survey_finds_the_exits_of_each_mouth_and_turns_back():
    """At each mouth of a T-shaped hall the survey keeps only the ch behaviors whose exits exist (the
    pictures on the side walls face the exits opposite them; the far one hangs centred where no exit
    opens), and the robot ends facing the way it came in, on the spot."""
    import math
    import torch
    from sim.body import SimBody
    from sim.floorplan import HALL_HALF, OPPOSITE, SIDE_VEC, generate
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(500000, 8)
    (hall,) = plan.halls
    assert len(hall.exits) == 3
    world = World(plan)
    left_of = {"n": "w", "w": "s", "s": "e", "e": "n"}            # the robot's left, heading n/w/s/e
    try:
        for side in hall.exits:
            far = OPPOSITE[side]
            truth = {b for b, s in (("chs", far), ("chl", left_of[far]), ("chr", OPPOSITE[left_of[far]]))
                     if s in hall.exits}
            (cx, cy), (sx, sy) = hall.rect.center, SIDE_VEC[side]
            yaw = math.atan2(-sy, -sx)
            world.reset_robot(cx + sx * (HALL_HALF - 0.3), cy + sy * (HALL_HALF - 0.3), yaw)
            start = world.pose()
            ex = Explorer(SimBody(world))
            assert ex._survey_hall() == truth, side
            assert world.pose() == pytest.approx(start, abs=1e-6) and ex.steps > 0
    finally:
        world.close()


def test_a_hall_mouth_is_named_by_the_picture_on_its_far_wall():
    """At each mouth of a hall the views kept for naming it show that mouth's own picture (on the wall
    facing it), not a side wall's (another mouth's, which the most picture-like region often was), and
    the robot ends as it stood.  Which picture a view shows is read from the simulator's segmentation."""
    import math
    import torch
    from agent.cli_explore import _PoseLog
    from agent.explore import Tracker
    from sim.body import SimBody
    from sim.floorplan import HALL_HALF, SIDE_VEC, generate
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(500000, 8)
    (hall,) = plan.halls
    world = World(plan)
    place_of = {b: lm.place for lid, b in world.landmark_bodies.items()
                for lm in plan.landmarks if lm.id == lid}
    try:
        for side in hall.exits:
            (cx, cy), (sx, sy) = hall.rect.center, SIDE_VEC[side]
            world.reset_robot(cx + sx * (HALL_HALF - 0.3), cy + sy * (HALL_HALF - 0.3), math.atan2(-sy, -sx))
            start = world.pose()
            body = _PoseLog(SimBody(world), world)
            ex = Explorer(body)
            s = ex._far_picture(Tracker(ex.eyes.cols))
            assert s.views and s.side == "hall", side
            assert world.pose() == pytest.approx(start, abs=1e-6)
            for (_, region), step in zip(s.views, s.steps):
                world.reset_robot(*body.poses[step])
                _, seg = world.render()
                c = region % ex.eyes.cols
                shown = Counter(place_of.get(b) for b in np.asarray(seg)[:, max(0, c - 1) * 16:(c + 2) * 16].ravel())
                shown.pop(None, None)
                assert shown.most_common(1)[0][0] == f"{hall.id}{side}", side
    finally:
        world.close()


def test_a_surveyed_hall_mouth_offers_only_its_exits():
    ex = Explorer(_NoBody())
    ex.rec.place("L5", "hall", landmark="L5", exits="chl chr")
    ex.rec.place("L6", "hall", landmark="L6")                       # not surveyed: every way is tried
    todo = set(ex._todo())
    assert {b for n, b in todo if n == "L5"} == {"chl", "chr"}
    assert {b for n, b in todo if n == "L6"} == {"chs", "chl", "chr"}


def test_a_known_hall_picture_at_a_mouth_of_other_exits_is_another_mouths(monkeypatch):
    """A cf ends at a hall whose picture the memory names L5, the mouth surveyed before as "chl chr":
    surveyed again, "chr chs" means another mouth of the hall, whose picture was taken for L5's; it is
    written as a new picture and mouth.  The same exits, or a survey not asked for, keep L5."""
    from agent.explore import CfEnd, Sighting
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    ex.rec.place("L5", "hall", landmark="L5", exits="chl chr")
    written = []

    def name_of(s):
        if not s.fresh:
            return "L5"
        written.append(s)
        return "L9"
    monkeypatch.setattr(ex, "_name_of", name_of)
    end = lambda: CfEnd("hall", [Sighting("hall", votes=Counter({"L5": 3}))], 40)
    monkeypatch.setattr(ex, "_survey_hall", lambda: {"chl", "chr"})
    assert ex._node_of(end(), survey=True) == "L5" and not written
    monkeypatch.setattr(ex, "_survey_hall", lambda: {"chr", "chs"})
    assert ex._node_of(end()) == "L5" and not written
    node = ex._node_of(end(), survey=True)
    assert node == "L9" and len(written) == 1 and ex.rec.graph.nodes["L9"]["exits"] == "chr chs"
    assert ex.rec.graph.nodes["L5"]["exits"] == "chl chr" and [e.kind for e in events] == ["misnamed hall"]


def test_a_door_picture_whose_frontal_views_name_a_hall_is_written_as_new(monkeypatch):
    """A picture passed at the side, not known by its passing views: frontal views that name an office
    picture name it; frontal views that name a hall mouth's picture (a hall's own side picture is
    known while passing, and not a door) mean an office picture taken for it, written as new."""
    from agent.explore import Sighting
    ex = Explorer(_NoBody())
    ex.rec.place("L5", "hall", landmark="L5", exits="chl chr")
    ex._names = 5
    said = {}
    monkeypatch.setattr(ex, "_look_at", lambda side: ([(RGB, 0)], [0], Counter({said["name"]: 3})))
    monkeypatch.setattr(ex.memory, "add_keys", lambda *a, **k: None)     # nothing written
    seen = lambda: Sighting("left", [(RGB, 0)], Counter({None: 2}), [0], [2])
    said["name"] = "L2"
    assert ex._name_of(seen()) == "L2"
    said["name"] = "L5"
    assert ex._name_of(seen()) == "L6" and ex._names == 6


def test_an_unnamed_facing_picture_is_the_one_its_door_point_holds_on_that_side(monkeypatch):
    """A facing picture that neither its view nor the look names, at a door point whose passing
    picture is known and that holds one picture on that side, is that picture (FACING_KNOWN); at a
    point with none there, or with a new passing picture, it is written as new."""
    from agent.explore import CfEnd, Sighting
    ex = Explorer(_NoBody())
    ex._names = 9
    point = ex.rec.door({"L2": "right", "L7": "left"})
    monkeypatch.setattr(ex, "_look_at", lambda side: ([(RGB, 0)], [0], Counter({None: 3})))
    monkeypatch.setattr(ex.memory, "add_keys", lambda *a, **k: None)     # nothing written
    passing = lambda: Sighting("right", [(RGB, 0)], Counter({"L2": 3}), [0], [2])
    facing = lambda: Sighting("left", [(RGB, 0)], Counter({None: 1}), [0], [2])
    assert ex._node_of(CfEnd("door", [passing(), facing()], 10, 3.0)) == point
    assert ex.rec.graph.nodes[point]["doors"] == {"L2": "right", "L7": "left"} and ex._names == 9
    other = ex.rec.door({"L3": "right"})
    got = ex._node_of(CfEnd("door", [Sighting("right", [(RGB, 0)], Counter({"L3": 3}), [0], [2]), facing()], 10, 3.0))
    assert got == other and ex.rec.graph.nodes[other]["doors"] == {"L3": "right", "L10": "left"}
    assert ex._name_of(facing()) == "L11"                 # no door point to go by: a new picture


def test_a_picture_whose_keys_agree_with_a_written_one_is_that_one(monkeypatch):
    """SAME_KEYS on: a picture no view names, whose keys (made from the views it would be written from) agree with a
    written picture's (mean cosine KEYS_SAME_COS or more), is that picture: no new name, its keys added
    to that picture's slots.  Keys that agree less, or only with a picture the compass rules out, or a
    sighting taken for a picture it cannot be (``fresh``), make a new picture."""
    from agent.explore import KEYS_SAME_COS, Sighting
    monkeypatch.setattr("agent.explore.SAME_KEYS", True)     # off by default (see its comment)
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    ex._names = 4
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(2, 16))
    b -= a * (a @ b) / (a @ a)                                # orthogonal to a
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)      # keys are unit vectors
    near = (a + 0.5 * b) / np.linalg.norm(a + 0.5 * b)       # cosine 0.89 with a
    assert KEYS_SAME_COS < 0.89
    ex.memory.add_keys("L2", np.stack([a, a]))
    monkeypatch.setattr(ex, "_look_at", lambda side: ([(RGB, 0)], [0], Counter({None: 3})))
    keys = {}
    monkeypatch.setattr(ex.memory.detector, "keys", lambda images, boxes=None: np.stack([keys["k"]] * len(images)))
    seen = lambda fresh=False, heading=None: Sighting("right", [(RGB, 0)], Counter({None: 2}), [0], [2],
                                                      heading=heading, fresh=fresh)
    keys["k"] = near
    assert ex._name_of(seen(heading=0.0)) == "L2" and ex._names == 4
    assert ex.memory.places == ["L2"] and ex.memory.slots == 2 + 2 and [e.kind for e in events] == ["same keys"]
    assert ex._name_of(seen(heading=math.pi)) == "L5"        # L2 passed on the right heading 0 before
    assert ex.memory.places == ["L2", "L5"]
    assert ex._name_of(seen(fresh=True)) == "L6"
    keys["k"] = b
    assert ex._name_of(seen()) == "L7"
    monkeypatch.setattr("agent.explore.SAME_KEYS", False)
    keys["k"] = near
    assert ex._name_of(seen(heading=0.0)) == "L8"             # off: written anew as before


def test_a_picture_the_votes_name_is_taken_only_if_its_keys_agree(monkeypatch):
    """KEYS_CHECK on: passing views that vote for L2 name L2 when their keys (pooled around the tracked
    picture) agree with L2's (mean cosine KEYS_KNOWN_COS or more); keys unlike L2's (the votes went to
    another picture in view) leave the picture unnamed: it is looked at face on, and written anew if
    that names nothing.  A hall's picture is left to the hall's own checks."""
    from agent.explore import KEYS_KNOWN_COS, Sighting
    monkeypatch.setattr("agent.explore.KEYS_CHECK", True)    # off by default (see its comment)
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    ex._names = 4
    a, b = np.eye(16)[:2]                                    # unit keys, cosine 0
    ex.memory.add_keys("L2", np.stack([a, a]))
    looked = []
    monkeypatch.setattr(ex, "_look_at", lambda side: looked.append(side) or ([(RGB, 0)], [0], Counter({None: 3})))
    keys = {}
    monkeypatch.setattr(ex.memory.detector, "keys", lambda images, boxes=None: np.stack([keys["k"]] * len(images)))
    seen = lambda side="right": Sighting(side, [(RGB, 0)] * 3, Counter({"L2": 3}), [0, 1, 2], [2, 2, 2])
    near = (a + 0.5 * b) / np.linalg.norm(a + 0.5 * b)       # cosine 0.89 with L2's keys
    assert KEYS_KNOWN_COS < 0.89
    keys["k"] = near
    assert ex._name_of(seen()) == "L2" and not looked and not events
    keys["k"] = b
    assert ex._name_of(seen()) == "L5" and looked == ["right"]
    assert [e.kind for e in events] == ["keys disagree", "wrote"] and events[0].place == "L2"
    assert ex._name_of(seen("hall")) == "L2"
    monkeypatch.setattr("agent.explore.KEYS_CHECK", False)
    assert ex._name_of(seen()) == "L2"                        # off: the votes' name, as before


def test_a_ch_whose_cf_finds_no_place_is_not_recorded(monkeypatch):
    """CH_NEEDS_CF on: a chs from a hall mouth whose cf then ends at a dead end records nothing (no
    corridor start with nothing after it); the ch is tried again later.  One whose cf reaches a door
    point records the start and the cf."""
    from agent.explore import CfEnd
    monkeypatch.setattr("agent.explore.CH_NEEDS_CF", True)     # off by default (see its comment)
    ex = Explorer(_NoBody())
    hall = ex.rec.place("L5", "hall", landmark="L5", exits="chs")
    ex._execute = lambda here, b, target, kind: True
    ex._open_cf = lambda ignore=frozenset(): CfEnd("dead end", [], 30)
    ex._node_of = lambda end, survey=False: None
    assert ex._try(hall, "chs") is None
    assert list(ex.rec.graph.nodes) == ["L5"] and (hall, "chs") in ex._todo()
    point = ex.rec.door({"L2": "left"})
    ex._node_of = lambda end, survey=False: point
    assert ex._try(hall, "chs") == point
    (start,) = ex.rec.graph.successors(hall)
    assert ex.rec.graph.edges[hall, start]["behavior"] == "chs" and ex.rec.graph.edges[start, point]["behavior"] == "cf"


def test_a_cf_after_an_oo_that_went_the_wrong_way_records_nothing():
    """Office O's left-hand door point l leads by cf to p.  A cf after oor that ends at p must have
    started at l, not at O's right-hand point r: nothing is recorded.  A point of another office may
    lead to p as well (a second predecessor, judged elsewhere)."""
    ex = Explorer(_NoBody())
    rec = ex.rec
    office = ex._office("L1")
    l, r, p, q = (rec.door({"L1": "left"}), rec.door({"L1x": "right"}), rec.door({"L2": "right"}),
                  rec.door({"L3": "left"}))
    rec.add(office, "ool", l)
    rec.add(office, "oor", r)
    rec.add(l, "cf", p)
    rec.add(ex._office("L3"), "oor", q)
    assert ex._office_sides(r) == {office: "right"} and ex._office_sides(l) == {office: "left"}
    assert ex._other_way_out(r, p) and not ex._other_way_out(l, p) and not ex._other_way_out(q, p)


def test_a_known_picture_passing_at_a_heading_it_cannot_have_is_written_as_new(monkeypatch):
    """Picture L2 passed on the right heading 0: on the right again it must pass heading about 0, on
    the left about 180 deg; passing otherwise (more than COMPASS_DEG off) it is another picture
    taken for L2, written as new.  A hall mouth is reached heading one way only.  The heading is the
    integral of the body's own commanded turns."""
    from agent.explore import COMPASS_DEG, CONTROL_DT, Gyro, Sighting
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    ex._names = 2
    monkeypatch.setattr(ex, "_look_at", lambda side: ([(RGB, 0)], [0], Counter({"L2": 3})))
    monkeypatch.setattr(ex.memory, "add_keys", lambda *a, **k: None)     # nothing written
    seen = lambda side, heading, name="L2": Sighting(side, [(RGB, 0)], Counter({name: 5}), [0], [2],
                                                    heading=heading)
    off = math.radians(COMPASS_DEG + 5)
    assert ex._name_of(seen("right", 0.0)) == "L2" and ex.headings == {("L2", "right"): 0.0}
    assert ex._name_of(seen("right", 2 * math.pi + 0.2)) == "L2"         # headings compare modulo a turn
    assert ex._name_of(seen("left", math.pi - 0.3)) == "L2"
    assert ex._name_of(seen("right", off)) == "L3" and ex._names == 3
    assert ex._name_of(seen("left", 0.0)) == "L4"
    assert [e.kind for e in events].count("compass") == 2
    assert ex._name_of(seen("hall", 1.0, "L7")) == "L7" and ex._name_of(seen("hall", 1.0 + off, "L7")) == "L5"
    assert ex._name_of(seen("right", None)) == "L2"                     # heading unsettled: no check
    class Spin:
        def act(self, vx, vy, om):
            return None
    gyro = Gyro(Spin())
    for _ in range(10):
        gyro.act(0.0, 0.0, 1.0)
    assert gyro.heading == pytest.approx(10 * CONTROL_DT)


def test_a_picture_passed_early_in_a_cf_can_have_a_heading_once_the_robot_runs_straight(monkeypatch):
    """The heading of a sighting is the mean of the cf's last COMPASS_STEPS gyro headings; a picture
    passed sooner (the door right after a ch) gets the mean of the steps so far from
    COMPASS_MIN_STEPS on, if they lie within COMPASS_SETTLED_DEG (not still turning), so the compass
    can rule its name out; without COMPASS_EARLY (off: see its comment) it has none."""
    import agent.explore as X
    monkeypatch.setattr(X, "COMPASS_EARLY", True)
    straight = [1.0, 1.01, 0.99]
    assert X.sighting_heading(straight) == pytest.approx(1.0)
    assert X.sighting_heading(straight[:X.COMPASS_MIN_STEPS - 1]) is None
    turning = [1.0, 1.1, 1.2, 1.3]                                    # 17 deg over four steps
    assert X.sighting_heading(turning) is None
    assert X.sighting_heading([0.1 * k for k in range(X.COMPASS_STEPS)]) == pytest.approx(0.45)
    monkeypatch.setattr(X, "COMPASS_EARLY", False)
    assert X.sighting_heading(straight) is None


def test_a_walk_runs_a_behavior_the_place_allows():
    """With no known way to what is left, the walk moves: it runs one of the behaviors the place allows
    (a surveyed hall's exits, never one ruled out; a door's office only when cf brought it there)."""
    ex = Explorer(_NoBody())
    ran = []
    ex._try = lambda here, b: ran.append((here, b)) or "somewhere"
    ex.rec.place("L5", "hall", landmark="L5", exits="chl chr chs")
    ex.impossible.add(("L5", "chs"))
    door = ex.rec.door({"L1": "left"})
    for _ in range(20):
        assert ex._wander("L5", None)[0] == "somewhere"
        ex._wander(door, "oor")
    assert {b for h, b in ran if h == "L5"} == {"chl", "chr"}
    assert {b for h, b in ran if h == door} == {"cf"}
    assert ex._wander(door, "cf")[1] in ("iol", "cf")
    ex.impossible |= {("L5", "chl"), ("L5", "chr")}
    assert ex._wander("L5", None) == (None, None)


def test_an_io_is_checked_by_looking_round():
    """The look round after io says office in an office and not at a corridor's door point; it turns a
    whole circle on the spot (to the nearest control step)."""
    import math
    import torch
    from agent.ground_truth import behavioral_graph
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.locate import office_start_pose
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(500000, 8)
    graph = behavioral_graph(plan)
    world = World(plan)
    try:
        for office in ("O1", "O2"):
            world.reset_robot(*office_start_pose(plan, office, 7))
            start = world.pose()
            assert Explorer(SimBody(world))._in_office(), office
            assert world.pose()[:2] == pytest.approx(start[:2], abs=1e-6)
            assert abs((world.pose()[2] - start[2] + math.pi) % (2 * math.pi) - math.pi) <= 0.051
        points = [a for _, a in graph.nodes(data=True) if a.get("kind") == "point" and "x" in a][:2]
        for a in points:
            world.reset_robot(a["x"], a["y"], a["heading"] + math.pi / 2)     # facing an office's wall
            assert not Explorer(SimBody(world))._in_office()
    finally:
        world.close()


def test_a_known_hall_picture_passed_at_the_side_is_not_a_door():
    """A cf into a hall can pass the hall's picture at the side before pd says hall; that picture once
    made an office door of the hall (and every triplet from it was wrong).  The cf goes on instead."""
    ex = Explorer(_LogBody())
    ex._behavior = lambda name: _Ahead()
    ex.rec.place("L5", "hall", landmark="L5")
    for place, kind in (("L5", "hall"), ("L2", "door")):
        frames = [_look(c, place=place) for c in (6, 7, 8, 9)] + [_look(None)] * 2
        frames += [Look("hall", None, None, 0.1, 0, [], None, RGB)] * 5
        it = iter(frames)
        ex.eyes.look = lambda obs: next(it)
        ex._cf_on = lambda beh, m, log=None: 0.0
        ex._facing = lambda look, side: []
        end = ex._open_cf()
        assert end.kind == kind, place


def test_a_picture_passed_just_before_a_hall_is_the_halls_side_wall_not_a_door(monkeypatch):
    """A picture on a hall's side wall leaves the view while the robot is still in the corridor: it
    made a door point no io could enter, cut out at the end with the one cf out of its corridor.  Past
    a picture the cf peeks HALL_PEEK_M on: pd saying hall there makes it go on into the hall; pd
    saying corridor brings the robot back to the door's stop, and the cf ends at that door."""
    from agent import explore
    from agent.explore import CONTROL_DT, DOOR_ON_M, HALL_PEEK_M, Sighting
    approach = None                             # metres driven up to the picture's passing
    for check, ahead, kind in ((False, "hall", "door"), (True, "hall", "hall"), (True, "corridor", "door")):
        monkeypatch.setattr(explore, "HALL_SIDE_CHECK", check)
        body = _LogBody()
        ex = Explorer(body)
        ex._behavior = lambda name: _Ahead()
        frames = [_look(c, place="L2") for c in (6, 7, 8, 9)] + [_look(None)] * 2
        frames += [Look(ahead, None, None, 0.1, 0, [], None, RGB)] * 5
        it = iter(frames)
        ex.eyes.look = lambda obs: next(it)
        cf_on = ex._cf_on                           # the door's DOOR_ON_M skipped; the peek drives
        ex._cf_on = lambda beh, m, log=None, cf_on=cf_on: 0.0 if m == DOOR_ON_M else cf_on(beh, m, log)
        ex._facing = lambda look, side: []
        ex.pd.predict = lambda gray, ahead=ahead: ahead
        ex._far_picture = lambda tracker: Sighting("hall", [(RGB, 35)], Counter({"L5": 3}), [0], [2])
        events = []
        ex.on_event = events.append
        end = ex._open_cf()
        assert end.kind == kind
        forward = sum(vx * CONTROL_DT for vx, _, om in body.commands if om == 0.0)
        if not check:
            approach = forward
        if kind == "hall":
            assert end.sightings[0].side == "hall" and [e.kind for e in events] == ["hall side"]
            assert forward >= approach + HALL_PEEK_M - 0.05
        else:
            assert end.sightings[0].side == "right" and not events
            assert forward == pytest.approx(approach, abs=1e-9)


def test_a_known_picture_needs_more_than_one_vote():
    """A picture not yet written gets a known name in about a quarter of its views: one vote (a facing
    door in one frame, a hall reached in one) does not name a known picture, nor do fewer votes than
    "unknown" got; split votes between two names go to the larger."""
    from agent.explore import _recognised
    assert _recognised(Counter({"L3": 1})) is None
    assert _recognised(Counter({"L3": 1, None: 12})) is None
    assert _recognised(Counter({"L3": 2, None: 2})) is None
    assert _recognised(Counter({"L3": 2, None: 1})) == "L3"
    assert _recognised(Counter({"L3": 4, "L9": 5, None: 3})) == "L9"


def test_a_hall_is_named_from_the_views_of_its_picture_on_the_way_in():
    """The far picture of a hall mouth is tracked as the cf approaches; the hall's sighting keeps those
    views (one frame at the mouth was too few to name or write it reliably)."""
    ex = Explorer(_LogBody())
    ex._behavior = lambda name: _Ahead()
    corridor = [_look(5, place="L4") for _ in range(5)]
    hall = [Look("hall", 35, 5, 0.9, 2, [], "L4", RGB, 35) for _ in range(4)]
    it = iter(corridor + hall)
    ex.eyes.look = lambda obs: next(it)
    end = ex._open_cf()
    assert end.kind == "hall"
    (s,) = end.sightings
    assert s.side == "hall" and len(s.views) == len(s.sizes) == len(s.steps) >= 6 and s.votes["L4"] >= 6
    from agent.explore import _recognised
    assert _recognised(s.votes) == "L4"


def test_a_lost_robot_names_a_hall_without_a_far_picture_by_its_most_picture_like_region(monkeypatch):
    """With FAR_PICTURE a hall mouth is named only by a picture near straight ahead; exploring, a
    mouth without one stays anonymous, but relocalising takes the most picture-like region instead
    (four hall ends without a name were "lost": eval 1000000 and 1000008 stopped early)."""
    import agent.explore as explore
    monkeypatch.setattr(explore, "FAR_PICTURE", True)

    def reach_hall(lost):
        ex = Explorer(_LogBody())
        ex._behavior = lambda name: _Ahead()
        hall = [Look("hall", 31, 1, 0.9, 2, [], "L4", RGB, 31) for _ in range(4)]   # a side wall's picture
        it = iter([_look(None) for _ in range(3)] + hall)
        ex.eyes.look = lambda obs: next(it)
        ex.eyes.central = lambda obs, within: Look("hall", None, None, 0.0, 0, [], None, RGB)
        return ex._open_cf(lost=lost)

    plain = reach_hall(False)
    assert plain.kind == "hall" and plain.sightings == []
    end = reach_hall(True)
    (s,) = end.sightings
    assert end.kind == "hall" and s.side == "hall" and s.votes["L4"] >= 1


def test_the_start_office_is_named_by_its_picture_right_after_leaving_it():
    """After the first oo the robot turns round and passes its own door's picture: written first, it
    names the start office (the simulator agrees it is O1's), the door point just left gets it on the
    oo's side, and the robot is at the door point the other way round, brought there by cf."""
    import torch
    from agent.cli_explore import _PoseLog, landmark_table
    from agent.explore import START
    from sim.body import SimBody
    from sim.floorplan import generate
    from sim.locate import office_start_pose
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(500001, 8)
    world = World(plan)
    try:
        world.reset_robot(*office_start_pose(plan, "O1", 0))
        body = _PoseLog(SimBody(world), world)
        writes, met = [], []

        def on(e):
            if e.kind == "wrote":
                writes.append((e.place, list(e.frames), list(e.regions)))
            if e.kind == "start picture":
                met.append(e.ok)

        ex = Explorer(body, on_event=on)
        at = ex._try(ex._office(START), "oor")
        assert met == [True] and landmark_table(world, body.poses, writes)["L1"] == "O1"
        g = ex.rec.graph
        assert "office-start" not in g and ("office-L1", "door-start-right") in g.edges
        assert g.nodes["door-start-right"]["doors"] == {"L1": "right"}
        assert g.nodes[at]["doors"].get("L1") == "left" and ex.moved_by == "cf"
    finally:
        world.close()


def test_a_start_picture_not_found_leaves_the_start_office_unnamed():
    """Nothing passed on the door's side (a dead end here): the start office keeps its name, nothing is
    merged, and the robot, somewhere unknown, is lost (the caller relocalises)."""
    from agent.explore import START, CfEnd
    ex = Explorer(_LogBody())
    ex._behavior = lambda name: _Ahead()
    ex._cf_on = lambda beh, m, log=None: 0.0
    ex._open_cf = lambda ignore=frozenset(): CfEnd("dead end", [], 30)
    ex._execute = lambda here, b, target, kind: True
    assert ex._try(ex._office(START), "oor") is None
    g = ex.rec.graph
    assert ("office-start", "door-start-right") in g.edges and g.nodes["door-start-right"]["doors"] == {"start": "right"}
    assert ex._start_met and ex.moved_by == "cf"


def test_an_edge_a_plan_failed_over_is_dropped_and_tried_again():
    """Most wrong edges were recorded from a wrong belief of where the robot stood; a plan over one
    fails.  Such an edge is dropped and its (place, behavior) untried again, once; an edge that plans
    ran over successfully more often than they failed stays."""
    from agent.explore import REDO_TRIES
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    ex.rec.add(ex.rec.door({"L1": "left"}), "cf", ex.rec.door({"L2": "left"}))
    ex.rec.add("door-L2-left", "cf", ex.rec.door({"L3": "right"}))
    ex.tries[("door-L1-left", "cf")] = 1
    ex.impossible.add(("door-L1-left", "cf"))
    ex.confirmed[("door-L2-left", "cf", "door-L3-right")] = 1
    ex._doubt([("door-L1-left", "cf", "door-L2-left"), ("door-L2-left", "cf", "door-L3-right")])
    g = ex.rec.graph
    assert not g.has_edge("door-L1-left", "door-L2-left") and g.has_edge("door-L2-left", "door-L3-right")
    assert ("door-L1-left", "cf") in ex._todo()
    assert [e.kind for e in events] == ["dropped"] and events[0].triplet == ("door-L1-left", "cf", "door-L2-left")
    for _ in range(REDO_TRIES + 1):         # re-recorded and failed again: dropped REDO_TRIES times in all
        ex.rec.add("door-L1-left", "cf", "door-L2-left")
        ex._doubt([("door-L1-left", "cf", "door-L2-left")])
    assert g.has_edge("door-L1-left", "door-L2-left") and len(events) == REDO_TRIES


def test_a_door_point_without_an_office_is_cut_out_and_its_cf_joined():
    """A hall's picture passing at the side makes a door point whose io ends in the hall: once every io
    from it has been tried and none entered an office, the cf into it and the cf out of it become one.
    A door whose io was never tried, or entered an office, or that the robot reached leaving an office,
    stays."""
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    rec = ex.rec
    a, fake, hall = rec.door({"L1": "left"}), rec.door({"L2": "right"}), rec.place("L3", "hall", landmark="L3")
    untried = rec.door({"L4": "left"})
    rec.add(a, "cf", fake)
    rec.add(fake, "cf", hall)
    rec.add(hall, "chs", untried)
    ex.io_failed[(fake, "ior")] = 1
    ex.io_failed[(a, "iol")] = 1                          # failed once, then entered
    rec.add(a, "iol", ex._office("L1"))
    left = rec.door({"L5": "right"})                      # the robot left office-L5 to it: a door
    rec.add(ex._office("L5"), "oor", left)
    rec.add(left, "cf", a)
    ex.io_failed[(left, "ior")] = 2
    assert ex._cut_doorless() == [fake]
    g = rec.graph
    assert fake not in g and g.edges[a, hall]["behavior"] == "cf"
    assert a in g and untried in g and left in g and g.has_edge(hall, untried)
    assert [(e.kind, e.place) for e in events] == [("cut", fake)]


def test_the_io_odometer_measures_the_forward_travel_before_the_turn():
    """TurnOdometer integrates the commands it passes on: 1 m straight, then a turn; the door is that
    metre plus the turn's lead ahead, and an io that never turned measured nothing."""
    from agent.explore import IO_TURN_LEAD_M, TurnOdometer
    body = _LogBody()
    odo = TurnOdometer(body)
    assert odo.door_ahead() is None
    for _ in range(20):
        odo.act(0.5, 0.0, 0.0)
    for _ in range(10):
        odo.act(0.2, 0.0, 1.0)                               # 1 rad: past 45 deg after 8 steps
    odo.act(0.5, 0.0, 0.0)
    assert len(body.commands) == 31                        # every command reached the body
    assert odo.turned and 1.1 < odo.forward < 1.2          # 1.0 m + the arc until the turn passed 45 deg
    assert odo.door_ahead() == pytest.approx(odo.forward + IO_TURN_LEAD_M[1])


def test_facing_doors_split_by_their_pictures_are_merged_by_odometry():
    """Two door points on opposite sides joined by a cf become one when the doors are within the
    graph's 0.75 m by odometry, and stay two when they are further apart; a measurement missing
    leaves them as they are."""
    from agent.explore import DOOR_ON_M
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    rec = ex.rec
    p, q, r = rec.door({"L1": "left"}), rec.door({"L2": "right"}), rec.door({"L3": "left"})
    rec.add(p, "cf", q)
    rec.add(q, "cf", r)
    rec.add(p, "iol", ex._office("L1"))
    rec.add(q, "ior", ex._office("L2"))
    rec.add(ex._office("L2"), "ool", q)
    ex.door_m[("L1", "left")] = 1.9                       # L1 hangs before its door: door 1.9 m on
    ex._cf_run(p, 1.0, q)                                 # L2's picture left the view 1.0 m further
    assert rec.resolve(q) == q and ex.cf_runs            # L2's door not measured yet: nothing merged
    ex.door_m[("L2", "right")] = 0.3                      # L2 hangs past its door
    ex._merge_facing()                                    # doors: 1.9 - 0.7 = 1.2 and 1.0 + 0.3 = 1.3 m on
    kept = rec.resolve(q)
    assert kept == p and rec.graph.nodes[p]["doors"] == {"L1": "left", "L2": "right"}
    assert rec.graph.edges[p, r]["behavior"] == "cf" and rec.graph.edges[p, "office-L2"]["behavior"] == "ior"
    assert rec.graph.edges["office-L2", p]["behavior"] == "ool" and not rec.graph.has_edge(p, p)
    assert [e.kind for e in events] == ["merged"] and ex.merged == [(p, q)] and not ex.cf_runs
    s = rec.door({"L4": "right"})
    rec.add(r, "cf", s)
    ex.door_m[("L3", "left")] = 0.3
    ex.door_m[("L4", "right")] = 0.3
    ex._cf_run(r, 1.0, s)                                 # doors 1.0 + 0.7 = 1.7 m apart: two points
    assert rec.resolve(s) == s and rec.graph.has_edge(r, s) and len(events) == 1
    assert DOOR_ON_M == pytest.approx(0.7)


def test_a_door_whose_picture_was_written_twice_is_merged_into_one_office():
    """Two door points on one side, doors within 0.75 m by odometry: one door, its picture not
    recognised a cf later and written again; the two names make one office."""
    ex = Explorer(_NoBody())
    rec = ex.rec
    x, y = rec.door({"L6": "left"}), rec.door({"L7": "left"})
    rec.add(x, "cf", y)
    rec.add(x, "iol", ex._office("L6"))
    rec.add(y, "iol", ex._office("L7"))
    ex.door_m[("L6", "left")] = 1.9
    ex.door_m[("L7", "left")] = 0.9
    ex._cf_run(x, 0.5, y)                                 # doors at 1.2 and 1.4 m on
    g = rec.graph
    assert rec.resolve(y) == x and g.nodes[x]["doors"] == {"L6": "left", "L7": "left"}
    assert rec.resolve("office-L7") == "office-L6" and "office-L7" not in g
    assert g.edges[x, "office-L6"]["behavior"] == "iol" and not g.has_edge(x, x)


def test_two_names_on_one_side_are_one_office_only_if_their_keys_agree():
    """Two names on one side of a door point were taken for one picture written twice and their
    offices merged; facing doors misread put two offices' pictures there, and one office was lost
    to every mission.  Keys that agree less than MIN_COS keep them two offices, and an event says so."""
    from agent.perception import LandmarkMemory
    for other, merged in (([[0.0, 1.0, 0.0]], False), ([[1.0, 0.1, 0.0]], True)):
        mem = LandmarkMemory(detector=object())
        mem.add_keys("L6", np.array([[1.0, 0.0, 0.0]], np.float32))
        mem.add_keys("L7", np.array(other, np.float32) / np.linalg.norm(other))
        ex = Explorer(_NoBody())
        ex.memory = mem                                   # keys only: no network needed
        events = []
        ex.on_event = events.append
        rec = ex.rec
        x = rec.door({"L6": "left"})
        rec.add(x, "iol", ex._office("L6"))
        rec.add(ex._office("L7"), "ool", x)
        rec.graph.nodes[x]["doors"]["L7"] = "left"         # as a misread facing picture puts it there
        ex._learn_start_office()
        assert (rec.resolve("office-L7") == "office-L6") is merged
        assert ("office-L7" in rec.graph) is not merged
        assert [e.kind for e in events] == ([] if merged else ["kept apart"])


def test_a_picture_written_under_two_names_is_one_place_in_the_finished_graph(monkeypatch):
    """At the end, two names whose keys agree (one picture missed as it passed and written anew) are
    merged in the result's graph and memory; the graph before that is kept, and an event says so."""
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    rec = ex.rec
    a, b, c = rec.door({"L1": "left"}), rec.door({"L2": "left"}), rec.door({"L3": "left"})
    rec.add(a, "iol", ex._office("L1"))
    rec.add(a, "cf", b)
    rec.add(b, "iol", ex._office("L2"))
    rec.add(b, "cf", c)
    rec.add(c, "iol", ex._office("L3"))
    unit = np.eye(4, dtype=np.float32)
    ex.memory.add_keys("L1", unit[[0, 0]])
    ex.memory.add_keys("L2", unit[[1]])
    ex.memory.add_keys("L3", (unit[0] + 0.1 * unit[2])[None] / np.linalg.norm(unit[0] + 0.1 * unit[2]))
    monkeypatch.setattr(ex, "_next", lambda here, arrived_by: None)
    monkeypatch.setattr(ex, "_todo", lambda: [])
    res = ex.run()
    assert [(k, d) for k, d, _ in res.pictures_merged] == [("L1", "L3")]
    assert "office-L3" not in res.graph and "office-L3" in res.unmerged
    assert res.graph.edges[b, a]["behavior"] == "cf" and res.graph.edges[a, "office-L1"]["behavior"] == "iol"
    assert res.memory.places == ["L1", "L2"] and res.memory.slots == 4
    assert [e.place for e in events if e.kind == "picture merged"] == ["L3"]


def test_an_office_without_edges_is_dropped_from_the_finished_graph(monkeypatch):
    """A second name on one side of a door point, kept apart, that nothing entered: its office node
    has no edge and is dropped at the end with an event; joined offices and the start office stay,
    and the exploration's own graph keeps it."""
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    rec = ex.rec
    a = rec.door({"L1": "left", "L9": "left"})
    rec.add(a, "iol", ex._office("L1"))
    rec.add(ex._office("L1"), "ool", a)
    ex._office("L9")
    ex._office("start")                                    # the start office, no edges yet: kept
    monkeypatch.setattr(ex, "_next", lambda here, arrived_by: None)
    monkeypatch.setattr(ex, "_todo", lambda: [])
    res = ex.run()
    assert "office-L9" not in res.graph and "office-L9" in rec.graph
    assert "office-L1" in res.graph and "office-start" in res.graph
    assert [e.place for e in events if e.kind == "dropped office"] == ["office-L9"]
    assert "same_picture" not in res.graph.graph               # no keys written: no pair to list
    monkeypatch.setattr("agent.explore.DROP_EDGELESS_OFFICES", False)
    assert "office-L9" in Explorer.run(ex).graph


def test_oio_is_tried_only_between_doors_that_odometry_puts_face_to_face(monkeypatch):
    """A point holds L1's door on the left and L2's on the right.  Both doors measured from it and
    0.1 m apart: each office offers oio; one that ends in an office having crossed the corridor
    straight records the facing one, one that went 0.5 m along it (doors 0.5 m apart: one decision
    point, but no oio in the ground truth) nothing, and neither office tries oio again; the robot is
    in the facing office all the same.  Doors apart by io odometry, or one not measured: no oio."""
    from agent.explore import OIO_ALONG_M
    ex = Explorer(_NoBody())
    rec = ex.rec
    p = rec.door({"L1": "left", "L2": "right"})
    a, b = ex._office("L1"), ex._office("L2")
    for key, side, m in (("L1", "left", 1.2), ("L2", "right", 1.3)):
        rec.add(p, "iol" if side == "left" else "ior", ex._office(key))
        ex.door_m[(key, side)], ex.door_at[(key, side)] = m, p
    ex.headings[("L1", "left")] = math.pi / 2               # the corridor runs along y
    assert "oio" in ex._options(a) and ex._facing_office(a) == b and ex._facing_office(b) == a

    def crossing(along):
        def execute(here, behavior, target, kind, body=None):
            body.track += [(0.0, 0.0, "office"), (0.0, 0.0, "corridor"), (1.8, along, "corridor"),
                           (2.5, along, "office")]
            return behavior == "oio"
        return execute
    monkeypatch.setattr(ex, "_in_office", lambda: True)
    monkeypatch.setattr(ex, "_learn_start_office", lambda: None)
    monkeypatch.setattr(ex, "_execute", crossing(OIO_ALONG_M + 0.25))
    assert ex._try(a, "oio") == b and not rec.graph.has_edge(a, b)       # in b all the same: not lost
    assert {(a, "oio"), (b, "oio")} <= ex.impossible and (a, "oio") not in ex._todo()
    ex.impossible.clear()
    monkeypatch.setattr(ex, "_execute", crossing(0.1))
    assert ex._try(a, "oio") == b and rec.graph.edges[a, b]["behavior"] == "oio"
    ex.door_m[("L2", "right")] = 1.7
    assert ex._facing_office(a) is None and ex._options(b) == ["oor", "ool"]
    del ex.door_at[("L2", "right")]
    ex.door_m[("L2", "right")] = 1.2
    assert ex._facing_office(a) is None
    q = rec.door({"L3": "left", "L4": "right"})            # L4's office never entered: not in the graph
    for key, side in (("L3", "left"), ("L4", "right")):
        ex.door_m[(key, side)], ex.door_at[(key, side)] = 1.0, q
    n = rec.graph.number_of_nodes()
    assert ex._facing_office(ex._office("L3")) is None and rec.graph.number_of_nodes() == n + 1


def test_the_track_odometer_reads_the_travel_along_the_corridor_between_corridor_frames():
    """Out of an office heading across the corridor (compass 0), a quarter turn left, 0.5 m along the
    corridor, a quarter turn back and on into the office opposite: the travel along the corridor
    between the first and the last corridor frame is 0.5 m, across it 0.75 m."""
    from agent.explore import CONTROL_DT, Gyro, TrackOdometer
    quarter = (0.0, 0.0, math.pi / 2 / (10 * CONTROL_DT))          # 10 steps: a quarter turn
    on = (0.5, 0.0, 0.0)                                           # 10 steps: 0.5 m
    moves = [on] * 10 + [quarter] * 10 + [on] * 10 + [(0.0, 0.0, -quarter[2])] * 10 + [on] * 10
    types = iter(["office"] * 2 + ["corridor"] * (len(moves) - 4) + ["office"] * 2)

    class Pd:
        def predict(self, gray):
            return next(types)

    t = TrackOdometer(Gyro(_LogBody()), Pd())
    for vx, vy, om in moves:
        t.observe()
        t.act(vx, vy, om)
    assert t.along(math.pi / 2) == pytest.approx(0.5) and t.along(0.0) == pytest.approx(0.75)
    assert TrackOdometer(Gyro(_LogBody()), Pd()).along(0.0) is None      # no frame seen


def test_the_finished_graph_says_where_each_office_picture_hangs_from_the_io_odometry():
    """An io after a cf found L2's door 2.7 m past where its picture left the view (the picture hangs
    before the door) and L3's 1.0 m (past it): each door point gets ``picture_past``, and the door
    point of the other direction the opposite; a picture whose door was never measured gets none,
    nor one measured in between (PICTURE_PAST_M)."""
    from agent.explore import PICTURE_PAST_M
    ex = Explorer(_NoBody())
    rec = ex.rec
    p, q, back = rec.door({"L2": "left", "L4": "right"}), rec.door({"L3": "left"}), rec.door({"L2": "right"})
    r = rec.door({"L5": "right"})
    ex.door_m[("L2", "left")], ex.door_m[("L3", "left")] = PICTURE_PAST_M[1] + 0.4, PICTURE_PAST_M[0] - 0.4
    ex.door_m[("L5", "right")] = sum(PICTURE_PAST_M) / 2
    ex._mark_picture_past()
    assert rec.graph.nodes[p]["picture_past"] == {"L2": False}
    assert rec.graph.nodes[q]["picture_past"] == {"L3": True}
    assert rec.graph.nodes[back]["picture_past"] == {"L2": True}
    assert "picture_past" not in rec.graph.nodes[r]
    ex.door_m[("L5", "right")] = PICTURE_PAST_M[0] - 0.4
    ex._mark_picture_past()
    assert rec.graph.nodes[r]["picture_past"] == {"L5": True}


def test_doors_close_together_are_put_in_door_order_by_odometry():
    """One stop showed two doors (one point) that odometry puts 1 m apart: two points, the nearer door
    first (0.8 m apart: still one); two points whose doors come in the other order than their
    pictures: swapped.  A cf from either of such a pair ignores both pictures (the second's may pass
    after the first's)."""
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    rec = ex.rec
    pre, p = rec.door({"L0": "left"}), rec.door({"L2": "left", "L1": "right"})
    rec.add(pre, "cf", p)
    rec.add(p, "iol", ex._office("L2"))
    rec.add(p, "ior", ex._office("L1"))
    ex.door_m[("L2", "left")], ex.door_at[("L2", "left")] = 1.9, p
    ex._split_facing(p)
    assert rec.graph.nodes[p]["doors"] == {"L2": "left", "L1": "right"}    # L1's door not measured yet
    ex.door_m[("L1", "right")], ex.door_at[("L1", "right")] = 1.1, p       # 0.8 m: below SPLIT_M, and
    ex._split_facing(p)                                                       # doors 0.5 m apart read so
    assert not ex.split and rec.graph.nodes[p]["doors"] == {"L2": "left", "L1": "right"}
    ex.door_m[("L1", "right")] = 0.9                                          # L1's door 1.0 m nearer
    ex._split_facing(p)
    first, second = ex.split[0]
    assert rec.graph.nodes[first]["doors"] == {"L1": "right"} and second == p
    assert rec.graph.edges[first, second].get("same_stop") and rec.graph.has_edge(pre, first)
    assert [e.kind for e in events] == ["split"] and ex._marks(second) == {"L1", "L2"}
    x, y, z = rec.door({"L5": "left"}), rec.door({"L6": "right"}), rec.door({"L7": "left"})
    rec.add(x, "cf", y)
    rec.add(y, "cf", z)
    ex.door_m[("L5", "left")], ex.door_m[("L6", "right")] = 1.9, 0.3
    ex._cf_run(x, 0.2, y)                     # L6's door: 0.7 + 0.2 + 0.3 - 1.9 = 0.7 m before L5's
    assert rec.resolve(y) == x and events[-1].kind == "merged"           # within 0.75 m: one point
    ex.door_m[("L7", "left")] = 1.9
    w = rec.door({"L8": "right"})
    rec.add(z, "cf", w)
    ex.door_m[("L8", "right")] = 0.1
    ex._cf_run(z, 0.1, w)                     # L8's door 1.0 m before L7's
    assert rec.graph.edges[w, z].get("same_stop") and not rec.graph.has_edge(z, w)
    assert events[-1].kind == "reordered" and ex.split[-1] == (w, z)


def test_a_door_passed_unseen_is_put_between_by_the_longer_cf():
    """Hall mouth H followed both door point a (cf 6.0 m) and b (cf 2.5 m): a's cf passed b's picture
    unseen and now ends at b; cf lengths within SKIPPED_DOOR_M, or a start that already follows a
    point, leave the two as they are."""
    from agent.explore import SKIPPED_DOOR_M
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    rec = ex.rec
    a, b = rec.door({"L1": "left"}), rec.door({"L2": "right"})
    h = rec.place("L3", "hall", landmark="L3")
    rec.add(a, "cf", h)
    ex._skipped_door(a, h, 6.0)
    assert rec.graph.has_edge(a, h) and not events           # one cf into H: nothing to say
    rec.add(b, "cf", h)
    ex._skipped_door(b, h, 2.5)
    g = rec.graph
    assert g.has_edge(a, b) and g.has_edge(b, h) and not g.has_edge(a, h)
    assert [e.kind for e in events] == ["skipped door"] and ex.inserted == [(a, b, h)]
    assert ex._cf_metres(a, b) is None                       # not measured: no ground for another insertion
    c, d = rec.door({"L4": "left"}), rec.door({"L5": "left"})
    k = rec.place("L6", "hall", landmark="L6")
    rec.add(c, "cf", k)
    ex._skipped_door(c, k, 4.0)
    rec.add(d, "cf", k)
    ex._skipped_door(d, k, 4.0 - SKIPPED_DOOR_M + 0.1)       # too close to tell: a conflict, kept
    assert g.has_edge(c, k) and g.has_edge(d, k) and len(events) == 1
    e, f = rec.door({"L7": "right"}), rec.door({"L8": "right"})
    m = rec.place("L9", "hall", landmark="L9")
    rec.add(e, "cf", m)
    ex._skipped_door(e, m, 8.0)
    rec.add(rec.door({"L10": "left"}), "cf", f)             # f already follows another point
    rec.add(f, "cf", m)
    ex._skipped_door(f, m, 2.0)
    assert g.has_edge(e, m) and g.has_edge(f, m) and len(events) == 1
    x, y1, y2 = rec.door({"L11": "left"}), rec.door({"L12": "left"}), rec.door({"L13": "right"})
    n = rec.place("L14", "hall", landmark="L14")
    g.add_edge(y1, y2, behavior="cf", same_stop=True)        # y1 and y2: doors close together, one stop
    rec.add(x, "cf", n)
    ex._skipped_door(x, n, 7.0)
    rec.add(y2, "cf", n)
    ex._skipped_door(y2, n, 3.0)
    assert g.has_edge(x, y1) and not g.has_edge(x, n) and ex.inserted[-1] == (x, y1, n)


def _doorless_point():
    """An explorer whose door point q follows p by cf, with q's one io tried once and failed."""
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    p, q = ex.rec.door({"L4": "left"}), ex.rec.door({"L6": "right"})
    ex.rec.add(p, "cf", q)
    ex.tries[(p, "cf")] = 1
    ex.io_failed[(q, "ior")] = 1
    return ex, p, q, events


def test_a_door_point_marked_by_a_halls_picture_is_dropped_and_its_cf_tried_again():
    """A hall's side picture passed before pd said hall made door point q; its io failed.  Once that
    picture names a hall mouth, q goes, the robot believing it is at q is at p, and p's cf is untried
    again (once); a door point an office was entered from stays."""
    ex, p, q, events = _doorless_point()
    rec = ex.rec
    ex._drop_doorless()
    assert q in rec.graph                                   # L6 not known as a hall yet
    rec.place("L6", "hall", landmark="L6")
    ex._drop_doorless()
    assert q not in rec.graph and rec.resolve(q) == p and (p, "cf") in ex._todo()
    assert [e.kind for e in events] == ["dropped door"]
    assert rec.door({"L6": "right"}) != p                    # its pair names nothing now
    r, s = rec.door({"L9": "left"}), rec.door({"L7": "right"})
    rec.add(r, "cf", s)
    rec.add(s, "ior", ex._office("L7"))
    rec.place("L7", "hall", landmark="L7")
    ex.io_failed[(s, "ior")] = 1
    ex._drop_doorless()
    assert s in rec.graph                                   # an office was entered from it: a door


def test_a_dead_end_door_point_is_dropped_and_its_picture_ignored_from_then_on():
    """Door point q (its io failed) has no cf out and none left to try (plans to it failed): it goes,
    p's cf is untried again and q's picture no longer makes a door; while q's cf can still be
    tried, or with a cf out of it, it stays."""
    from agent.explore import TRIES
    ex, p, q, events = _doorless_point()
    rec = ex.rec
    ex.tries[(q, "cf")] = TRIES - 1
    ex._drop_doorless()
    assert q in rec.graph and not ex.not_doors               # its cf can still be tried
    ex.tries[(q, "cf")] = TRIES
    ex._drop_doorless()
    assert q not in rec.graph and rec.resolve(q) == p and (p, "cf") in ex._todo()
    assert ex.not_doors == {"L6"} and [(e.kind, e.detail) for e in events] == [("dropped dead end", p)]
    r, s, t = rec.door({"L9": "left"}), rec.door({"L7": "right"}), rec.door({"L8": "left"})
    rec.add(r, "cf", s)
    rec.add(s, "cf", t)
    ex.io_failed[(s, "ior")] = 1
    ex.impossible.add((s, "cf"))
    ex._drop_doorless()
    assert s in rec.graph                                   # a cf out of it: _cut_doorless joins it


def test_the_exploration_benchmark_judges_each_split_by_the_ground_truth():
    import networkx as nx
    mod = _benchmark("explore_buildings")
    truth = nx.DiGraph()
    truth.add_edge("EO8r", "EO7r", behavior="cf")
    truth.add_edge("EO7r", "O7", behavior="iol")
    score = {"_objects": {"truth": truth}, "match": {"p": "EO8r", "q": "EO7r", "o": "O7"},
             "split": [["p", "q"], ["q", "p"], ["q", "o"], ["p", "x"]]}
    assert mod.true_cf_pairs(score, "split") == 1          # only p then q is a true pair of points in the true order
    score["skipped"] = [["p", "q"], ["q", "o"]]
    assert mod.true_cf_pairs(score, "skipped") == 1   # q -> o is an iol in the truth, not a cf
    score["landmark_places"] = {"L1": "O1", "L2": "O2", "L3": "O1"}
    assert mod.one_place(score, [["L1", "L3"], ["L1", "L2"], ["L1", "L9"], ["L9", "L8", 0.9]]) == 1


def test_the_belief_benchmark_sorts_recorded_edges_by_cause():
    """benchmarks/explore_beliefs.py: a wrong triplet is blamed on the start belief, the end's name
    or the motion, from the true places at its start and end."""
    mod = _benchmark("explore_beliefs")
    truth = {("A", "cf", "B"), ("B", "cf", "C"), ("H", "chl", "S"), ("S", "cf", "D")}
    match = {"a": "A", "b": "B", "c": "C", "h": "H", "d": "D"}
    assert mod.classify(truth, match, ("a", "cf", "b"), "A", "B") == "right"
    assert mod.classify(truth, match, ("a", "cf", "c"), "B", "C") == "start belief wrong"
    assert mod.classify(truth, match, ("a", "cf", "c"), "A", "B") == "end misnamed (motion right)"
    assert mod.classify(truth, match, ("a", "cf", "c"), "A", "D") == "end misnamed (motion wrong too)"
    assert mod.classify(truth, match, ("a", "cf", "c"), "A", "C") == "motion wrong"
    assert mod.classify(truth, match, ("h", "chl", "d"), "H", "D") == "right"       # ch + cf as one
    assert mod.classify(truth, match, ("x", "cf", "b"), "A", "B") == "unmatched"


def test_a_robot_lost_inside_a_hall_leaves_it_before_relocalising():
    """A lost cf that meets a steady hall at once started inside the hall, where the picture in view
    seldom names the nearest mouth: the robot leaves the hall first and relocalises in the corridor;
    a hall reached from a corridor is still named.  Leaving does not use up the attempts."""
    from agent.explore import CfEnd, INSIDE_HALL_STEPS, LEAVE_HALL_TRIES, Sighting

    def relocalise(ends):
        ex = Explorer(_LogBody())
        it = iter(ends)
        ex._open_cf = lambda ignore=frozenset(), lost=False: next(it)
        ex.pd.predict = lambda gray: "corridor"
        left = []
        ex._leave_hall = lambda: left.append(1) or True
        ex._node_of = lambda end: {"door": "door-L2-left", "hall": "L7"}[end.kind]
        return ex._relocalise(), len(left)

    hall = CfEnd("hall", [Sighting("hall", [(RGB, 30)], Counter({"L7": 3}))], 3)
    door = CfEnd("door", [Sighting("left", [(RGB, 30)], Counter({"L2": 3}))], 40)
    assert relocalise([hall, door]) == ("door-L2-left", 1)
    far = CfEnd("hall", hall.sightings, INSIDE_HALL_STEPS + 5)
    assert relocalise([far]) == ("L7", 0)
    dead = CfEnd("dead end", [], 30)
    ends = [hall] * LEAVE_HALL_TRIES + [dead] * 3 + [door]
    assert relocalise(ends) == ("door-L2-left", LEAVE_HALL_TRIES)
    assert relocalise([hall] * (LEAVE_HALL_TRIES + 1)) == ("L7", LEAVE_HALL_TRIES)


def test_leaving_a_hall_from_its_corners_ends_in_a_corridor():
    """From each corner of a hall, facing into it (where failed ch runs left the robot), the cf net
    turning round where it stalls drives out into a corridor (pd says corridor near walls too, so
    it must go on without hitting one)."""
    import math
    import torch
    from sim.body import SimBody
    from sim.floorplan import HALL_HALF, generate
    from sim.world import World
    torch.set_num_threads(1)
    plan = generate(500000, 8)
    (hall,) = plan.halls
    (cx, cy), c = hall.rect.center, HALL_HALF - 0.5
    world = World(plan)
    try:
        for sx, sy in ((1, 1), (-1, -1)):
            world.reset_robot(cx + sx * c, cy + sy * c, math.atan2(sy, sx))
            ex = Explorer(SimBody(world))
            assert ex._leave_hall()
            x, y, _ = world.pose()
            assert plan.place_type_at(x, y) == "corridor", (sx, sy)
    finally:
        world.close()


def test_the_dead_zone_count_finds_the_door_a_cf_after_an_oo_skips():
    """benchmarks/oo_dead_zone.py on eval plan 1000016: O2's door is 1 m past O1's on the other wall,
    its picture 1.25 m behind a robot that left O1 northwards; a cf from there skips it to the hall
    unless the robot backs more than 2.7 m first.  Backing 1.5 m finds more next doors than not."""
    from sim.floorplan import generate
    mod = _benchmark("oo_dead_zone")
    plan = generate(1000016, 8)
    stops = {back: mod.first_stops(plan, 1.4, back, 1.45) for back in (0.0, 1.5, 3.0)}
    assert [stops[b][("O1", "r")] for b in (0.0, 1.5, 3.0)] == ["skips to the corridor's end"] * 2 + ["right"]
    right = {b: sum(how == "right" for how in s.values()) for b, s in stops.items()}
    assert right[1.5] > right[0.0] and len(stops[0.0]) == len(stops[1.5])


def test_the_finished_graph_is_completed_from_the_corridors_order_of_doors():
    """A cf that the other direction shows passing a door is re-routed through that door's point, and
    an io never tried where one known office's picture passed is added; each change is an event."""
    events = []
    ex = Explorer(_NoBody(), on_event=events.append)
    rec = ex.rec
    fwd = [rec.door({k: "left"}) for k in ("L1", "L2", "L3")]
    back = [rec.door({k: "right"}) for k in ("L3", "L2", "L1")]
    rec.add(fwd[0], "cf", fwd[1])
    rec.add(fwd[1], "cf", fwd[2])
    rec.add(back[0], "cf", back[2])                        # skipped L2's door coming back
    rec.add(fwd[0], "iol", ex._office("L1"))
    out = ex._complete([(fwd[0], "iol"), (back[1], "ior"), (back[2], "ior")])
    g = rec.graph
    assert [(u, v) for u, v, b in g.out_edges(back[0], data="behavior") if b == "cf"] == [(back[0], back[1])]
    assert g.edges[back[1], back[2]] == {"behavior": "cf", "inferred": True}
    assert g.edges[back[2], "office-L1"] == {"behavior": "ior", "inferred": True}
    assert not g.has_edge(back[1], "office-L2")            # office-L2 was never entered: nothing to add
    assert len(out) == 2 and [e.kind for e in events] == ["completed", "completed"]


def test_cli_explore_writes_the_graph_and_says_what_triplet_text_leaves_out(tmp_path, capsys):
    import json

    from agent.cli import main
    from agent.graph import load_graph
    g_txt, g_json, score = tmp_path / "g.txt", tmp_path / "g.json", tmp_path / "s.json"
    assert main(["explore", "--seed", "3", "--offices", "2", "--max-activations", "2", "--quiet",
                 "--graph-out", str(g_txt), "--json", str(score)]) == 0
    out = capsys.readouterr().out
    assert f"{g_txt} holds the triplets only" in out
    assert load_graph(g_txt).number_of_edges() == json.loads(score.read_text())["edges"]["learned"]
    assert main(["explore", "--seed", "3", "--offices", "2", "--max-activations", "2", "--quiet",
                 "--graph-out", str(g_json)]) == 0
    assert "holds the triplets only" not in capsys.readouterr().out
    assert load_graph(g_json).number_of_nodes() == load_graph(g_txt).number_of_nodes()
