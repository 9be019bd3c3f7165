"""The Python API: missions in English or to a place, read back plan, activations, trajectory, outcome.

Driven by the expert (fast, ground truth), so these tests are about the API, not about the learned
behaviors (tests/agent/test_missions* cover those)."""
import pytest

from agent.api import Building, DirectionError, Robot, resolve_executor
from agent.errors import BehavenavError

ROUTE = "leave the office and turn left. office 4 is the second door on the right"


@pytest.fixture(scope="module")
def building():
    return Building.generate(seed=0, offices=16)


@pytest.fixture
def robot(building):
    with Robot(building, "O1", executor="expert") as r:
        yield r


def test_follow_reads_back_plan_activations_trajectory_and_outcome(robot):
    events = []
    m = robot.follow(ROUTE, on_event=events.append)
    assert m.plan == [("O1", "ool", "EO1r"), ("EO1r", "cf", "EO2r"), ("EO2r", "cf", "EO4r"), ("EO4r", "ior", "O4")]
    assert [a.behavior for a in m.activations] == ["ool", "cf", "ior"]     # consecutive cf: one activation
    assert [e.kind for e in events] == ["start", "end"] * 3
    assert m.reached and m.true_place == "O4" and m.believed_place == "O4" and m.why == "reached O4"
    assert len(m.trajectory) > 50
    # the trajectory ends inside office 4, and the robot's own trajectory grew by it
    x, y = m.trajectory[-1]
    assert robot.building.floor.place_type_at(x, y) == "office"
    assert robot.trajectory[-1] == m.trajectory[-1]
    assert robot.where() == ("O4", "O4")


def test_go_to_plans_from_where_the_robot_is(robot):
    robot.follow(ROUTE)
    m = robot.go_to("O9")
    assert m.plan[0][0] == "O4" and m.plan[-1][2] == "O9" and m.reached
    assert robot.where() == ("O9", "O9") and len(robot.missions) == 2


def test_a_direction_that_cannot_be_followed_does_not_move_the_robot(robot):
    before = (robot.pose, list(robot.trajectory))
    for text, says in (("go to office 42", "unknown place 'office 42'"), ("fly to the moon", "no directions found"),
                       ("", "say where to go")):
        with pytest.raises(DirectionError, match=says):
            robot.follow(text)
    with pytest.raises(DirectionError, match="unknown goal place"):
        robot.go_to("O99")
    assert (robot.pose, robot.trajectory) == before and robot.missions == []


def test_should_stop_interrupts_between_activations(robot):
    ended = []
    m = robot.follow(ROUTE, on_event=lambda e: ended.append(e) if e.kind == "end" else None,
                     should_stop=lambda: len(ended) >= 1)
    assert m.result.interrupted and not m.reached
    assert [a.behavior for a in m.activations] == ["ool"]
    assert robot.place == "EO1r" and "stopped by the user" in m.why
    m2 = robot.follow("take the second door on the right")       # goes on from the corridor
    assert m2.plan[0][0] == "EO1r" and m2.reached and m2.true_place == "O4"


def test_reset_and_pictures(robot, tmp_path):
    robot.follow(ROUTE)
    robot.reset()
    assert robot.where() == ("O1", "O1") and len(robot.trajectory) == 1
    robot.follow(ROUTE)
    assert robot.save_map(tmp_path / "m.png").stat().st_size > 1000
    assert robot.save_view(tmp_path / "v.png").stat().st_size > 1000
    with pytest.raises(BehavenavError, match="must start in an office"):
        robot.reset("EO1r")


def test_graph_file_without_a_seed_plans_but_does_not_drive(tmp_path, building):
    from agent.graph import save_graph
    save_graph(building.graph, tmp_path / "g.txt")          # triplet text: no seed recorded
    b = Building.load(tmp_path / "g.txt")
    assert b.floor is None and "no building to drive in" in b.describe()
    r = Robot(b, "O1")
    assert r.plan_to("O4")[-1] == ("EO4r", "ior", "O4")
    with pytest.raises(BehavenavError, match="no world to drive in"):
        r.follow(ROUTE)
    save_graph(building.graph, tmp_path / "g.json")         # node-link keeps the seed
    assert Building.load(tmp_path / "g.json").seed == 0


def test_unknown_executor_is_a_clear_error():
    with pytest.raises(BehavenavError, match="accepted: auto, vision, expert"):
        resolve_executor("magic")


def test_demo_with_the_expert(tmp_path, capsys):
    from agent.cli import main
    assert main(["demo", "--executor", "expert", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert 'direction   "Leave the office and turn left.' in out and "goal O9" in out
    assert "executing   with the expert" in out and "outcome     SUCCESS: reached O9" in out
    assert all((tmp_path / f).stat().st_size > 1000 for f in ("map.png", "route.png", "view.png"))
    assert main(["demo", "--executor", "expert", "--out", str(tmp_path), "--direction", "go to office 42"]) == 1
    assert "could not follow it: unknown place 'office 42'" in capsys.readouterr().out
