"""The REPL, driven through prompt_toolkit's input pipe as a person would type (expert executor: fast)."""
import os
import signal

import pytest
from prompt_toolkit.document import Document
from prompt_toolkit.input import create_pipe_input
from prompt_toolkit.output import DummyOutput

from agent.repl import Session, _completer, _stop_on_sigint, run_repl

ROUTE = "leave the office and turn left. office 4 is the second door on the right"


def _repl(tmp_path, keys: str, **kw) -> tuple[Session, str]:
    lines: list[str] = []
    session = Session(executor="expert", out_dir=tmp_path, say=lines.append, **kw)
    with create_pipe_input() as inp:
        inp.send_text(keys)
        run_repl(session, input=inp, output=DummyOutput())
    session.close()
    return session, "\n".join(lines)


def test_a_direction_shows_parse_plan_live_activations_and_outcome(tmp_path):
    session, out = _repl(tmp_path, ROUTE + "\n:where\n:quit\n")
    assert "parse     exit(left, office)  enter(right, office 4, #2)" in out
    assert "plan      4 triplets, 3 activations, goal O4" in out and "<EO4r | ior | O4>" in out
    assert "  ool  O1 -> EO1r" in out and "  ior  EO4r -> O4" in out       # one line per activation
    assert "believes  O4   really at O4" in out and "outcome   SUCCESS: reached O4" in out
    assert "really    O4  (x" in out                                      # :where
    assert session.done


def test_unfollowable_directions_get_a_message_and_the_robot_stays(tmp_path):
    session, out = _repl(tmp_path, "go to office 42\nfly to the moon\n:where\n\x04")   # Ctrl-D leaves
    assert "cannot follow that: unknown place 'office 42'" in out
    assert "expected words like 'exit', 'turn left'" in out
    assert out.count("the robot did not move") == 2
    assert "really    O1" in out and not session.robot.missions


def test_meta_commands(tmp_path):
    keys = ":help\n:plan O1 O9\n:go O9\n:map\n:view v.png\n:explore 1\n:reset\n:bogus\n:go\n:seed 3\n:quit\n"
    session, out = _repl(tmp_path, keys)
    assert ":save FILE" in out and ":plan A B" in out                        # :help
    assert "goal O9" in out and 'in words  "Leave the office and turn left.' in out   # :plan
    assert "outcome   SUCCESS: reached O9" in out                            # :go
    assert (tmp_path / "behavenav-map.png").stat().st_size > 1000            # :map (default name)
    assert (tmp_path / "v.png").stat().st_size > 1000                        # :view
    import importlib.util
    if importlib.util.find_spec("agent.explore") is None:                  # :explore
        assert "explore   not available yet" in out
    else:                                                                  # one activation of exploring
        assert "explored  " in out and "activations" in out and "explored-graph.json" in out
    assert "reset     the robot is back in O1" in out
    assert "unknown command :bogus" in out and "usage: :go PLACE" in out
    assert "building  seed 3: 16 offices, 5 corridors, 1 junction" in out    # :seed
    assert session.robot.building.seed == 3 and session.robot.where() == ("O1", "O1")


def test_ctrl_c_at_the_prompt_does_not_leave(tmp_path):
    session, out = _repl(tmp_path, "\x03:where\n:quit\n")
    assert "really    O1" in out and session.done


def test_ctrl_c_during_a_mission_sets_the_stop_flag_instead_of_raising():
    import threading
    flag = threading.Event()
    before = signal.getsignal(signal.SIGINT)     # Python's default, or SIG_IGN when run as a background job
    with _stop_on_sigint(flag):
        assert signal.getsignal(signal.SIGINT) is not before
        os.kill(os.getpid(), signal.SIGINT)
    assert flag.is_set()
    assert signal.getsignal(signal.SIGINT) is before                       # restored afterwards


def test_a_stopped_mission_leaves_the_repl_running(tmp_path):
    lines: list[str] = []
    session = Session(executor="expert", out_dir=tmp_path, say=lines.append)
    session.stop_after = 1                       # as if Ctrl-C came during the first activation
    turn = session.handle(ROUTE)
    assert turn.mission.result.interrupted and "stopped by the user" in turn.mission.why
    assert session.robot.place == "EO1r"
    session.stop_after = None
    turn = session.handle("take the second door on the right")
    assert turn.mission.reached and turn.mission.true_place == "O4"
    session.close()


def test_completion_of_commands_and_places(tmp_path):
    session = Session(executor="expert", out_dir=tmp_path, say=lambda _: None)
    comp = _completer(session)
    got = lambda text: [c.text for c in comp.get_completions(Document(text), None)]
    assert got(":m") == [":map"] and ":save" in got(":s")
    assert "O11" in got("go to O1") and "kitchen" in got("go to the kit")
    session.close()


def test_save_writes_a_transcript_that_replays(tmp_path):
    from agent.transcript import load_transcript, replay
    path = tmp_path / "s.txt"
    _repl(tmp_path, f"{ROUTE}\ngo to office 42\n:go O9\n:save {path}\n:quit\n")
    text = path.read_text()
    assert "building: seed 0, offices 16" in text and "> go to office 42" in text and "reached: O9" in text
    result = replay(load_transcript(path), out_dir=tmp_path, report=lambda _: None)
    assert (result.passed, result.failed) == (3, 0)


@pytest.mark.parametrize("argv", [["repl", "--offices", "0"], ["repl", "--start", "EO1r"]])
def test_bad_arguments_are_one_line(argv, capsys):
    from agent.cli import main
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("behavenav repl: error:") and err.count("\n") == 1


def test_piped_stdin_runs_line_by_line(monkeypatch, capsys):
    import io
    from agent.cli import main
    monkeypatch.setattr("sys.stdin", io.StringIO(":plan O1 O4\n:quit\n"))
    assert main(["repl", "--executor", "expert"]) == 0
    assert "<EO4r | ior | O4>" in capsys.readouterr().out
