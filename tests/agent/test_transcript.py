"""Transcripts: the documented format, its errors (file:line and what is accepted), replay verdicts."""
import pytest

from agent.errors import BehavenavError
from agent.transcript import load_transcript, parse_transcript, replay

HEAD = "building: seed 0, offices 16\nexecutor: expert\n"


def _replay(text, tmp_path):
    lines = []
    result = replay(parse_transcript(text, "t.txt"), out_dir=tmp_path, report=lines.append)
    return result, "\n".join(lines)


def test_parse_reads_headers_steps_and_expectations():
    t = parse_transcript(HEAD + "start: O4  # comment\n\n> leave the office   # not a comment here\n"
                         "plan: <O4 | ool | EO4l>\nplan: <EO4l | cf | EO2l>\nreached: O2\n> :where\nat: O2\n", "t.txt")
    assert (t.seed, t.offices, t.start, t.executor) == (0, 16, "O4", "expert")
    assert [s.line for s in t.steps] == ["leave the office", ":where"]
    assert t.steps[0].plan == [("O4", "ool", "EO4l"), ("EO4l", "cf", "EO2l")] and t.steps[0].lineno == 5
    assert t.steps[0].expect == {"reached": "O2"} and t.steps[1].expect == {"at": "O2"}


@pytest.mark.parametrize("text, says", [
    ("> leave\n", "t.txt:1: the transcript must start with 'building: seed N, offices K'"),
    ("building: 0 16\n", "t.txt:1: building: takes 'seed N, offices K'"),
    (HEAD + "> go\nplan: O1 ool EO1r\n", "t.txt:4: plan: takes triplets in the paper's notation"),
    (HEAD + "> go\nreachd: O1\n", "t.txt:4: cannot read 'reachd: O1'; expected '> typed line', a header"),
    (HEAD + "reached: O1\n", "t.txt:3: 'reached:' says what a typed line must do"),
    (HEAD + "> go\nreached: O1\nreached: O2\n", "t.txt:5: 'reached:' given twice"),
    (HEAD + "> go\nstart: O2\n", "t.txt:4: 'start:' is a header"),
    (HEAD + "> go\nstop-after: two\n", "t.txt:4: stop-after: takes a number"),
    ("building: seed 0, offices 16\nexecutor: magic\n", "t.txt:2: executor: takes vision, expert or auto"),
    ("# nothing\n", "t.txt:1: no 'building: seed N, offices K' line"),
])
def test_mistakes_name_file_line_and_what_is_accepted(text, says):
    with pytest.raises(BehavenavError) as exc:
        parse_transcript(text, "t.txt")
    assert str(exc.value).startswith(says)


def test_missing_file_is_one_clear_error(tmp_path):
    with pytest.raises(BehavenavError, match="does not exist"):
        load_transcript(tmp_path / "nope.txt")


def test_replay_passes_what_happens_and_fails_what_does_not(tmp_path):
    good = HEAD + ("> leave the office and turn left. office 4 is the second door on the right\n"
                   "plan: <O1 | ool | EO1r> <EO1r | cf | EO2r> <EO2r | cf | EO4r> <EO4r | ior | O4>\nreached: O4\n"
                   "> go to office 42\nerror: unknown place\nat: O4\n"
                   "> :plan O4 O9\ngoal: O9\nsays: in words\n")
    result, out = _replay(good, tmp_path)
    assert (result.passed, result.failed) == (3, 0) and out.count("pass t.txt:") == 3
    bad = HEAD + ("> leave the office and turn left. office 4 is the second door on the right\nreached: O2\n"
                  "> go to office 42\n"          # an error nobody expected
                  "> :where\nerror: nothing\n"  # no error came
                  "> :plan O1 O4\nplan: <O1 | oor | EO1l>\n")
    result, out = _replay(bad, tmp_path)
    assert (result.passed, result.failed) == (0, 4)
    assert "FAIL t.txt:3" in out and "expected to reach O2, reached O4" in out
    assert "unexpected error: unknown place 'office 42'" in out
    assert "expected an error containing 'nothing', but the line was accepted" in out
    assert "expected plan <O1 | oor | EO1l>, got <O1 | ool | EO1r>" in out


def test_stop_after_replays_an_interrupted_mission(tmp_path):
    text = HEAD + ("> leave the office and turn left. office 4 is the second door on the right\nstop-after: 1\n"
                   "failed: stopped by the user\nbelieves: EO1r\n"
                   "> take the second door on the right\nreached: O4\n")
    result, out = _replay(text, tmp_path)
    assert (result.passed, result.failed) == (2, 0), out


def test_cli_replay_exit_status(tmp_path, capsys):
    from agent.cli import main
    ok, bad = tmp_path / "ok.txt", tmp_path / "bad.txt"
    ok.write_text(HEAD + "> :plan O1 O4\ngoal: O4\n")
    bad.write_text(HEAD + "> :plan O1 O4\ngoal: O9\n")
    assert main(["replay", str(ok)]) == 0
    assert "1 turns in 1 transcript: 1 passed, 0 failed" in capsys.readouterr().out
    assert main(["replay", str(ok), str(bad)]) == 1
    out = capsys.readouterr().out
    assert "expected goal O9, got O4" in out and "mismatches in " + str(bad) in out
    (tmp_path / "broken.txt").write_text("> hi\n")
    assert main(["replay", str(tmp_path / "broken.txt")]) == 2
    assert "broken.txt:1:" in capsys.readouterr().err
