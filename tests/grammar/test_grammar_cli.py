"""``behavenav translate``: JSON lines out, one-line errors for the whole run, per-line errors inline."""
from __future__ import annotations

import io
import json

import pytest
from grammar_fixtures import DATA, make_building

from agent.cli import main
from agent.graph import save_graph


def run(argv, stdin, monkeypatch, capsys):
    monkeypatch.setattr("sys.stdin", io.StringIO(stdin))
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def graph_file(tmp_path):
    path = tmp_path / "building.json"
    save_graph(make_building(), path)
    return path


def test_one_json_object_per_line(graph_file, monkeypatch, capsys):
    rc, out, err = run(["translate", "--graph", str(graph_file), "--start", "O1"],
                       "exit right and enter the second door on the left\n\ngo to office 99\n", monkeypatch, capsys)
    assert rc == 0 and err == ""
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == 3  # the blank line gets its own (error) line, so output stays aligned
    first, blank, unknown = lines
    assert first["plan"] == [["O1", "oor", "EO1r"], ["EO1r", "cf", "EO2r"], ["EO2r", "cf", "EO3r"], ["EO3r", "iol", "O3"]]
    assert first["goal"] == "O3" and first["error"] is None
    assert first["instruction"] == "exit right and enter the second door on the left"
    assert blank["error"] and "empty" in blank["error"] and blank["plan"] == []
    assert "unknown place" in unknown["error"] and unknown["goal"] is None


def test_explain_adds_ir_and_trace(graph_file, monkeypatch, capsys):
    rc, out, _ = run(["translate", "--graph", str(graph_file), "--start", "O1", "--explain"],
                     "exit right and enter the second door on the left\n", monkeypatch, capsys)
    line = json.loads(out)
    assert [s["step"] for s in line["ir"]] == ["exit", "enter"]
    assert line["ir"][1]["ordinal"] == 2 and line["ir"][1]["side"] == "left"
    assert [t["how"] for t in line["trace"]["walk"]] == ["followed", "followed"]


def test_accepts_the_shared_zang_maps_as_they_are(monkeypatch, capsys):
    rc, out, _ = run(["translate", "--graph", str(DATA / "zang_map139.json"), "--start", "O-0"],
                     "exit to the right, go straight through hall-0, turn left at end of hall, "
                     "first door on the left\n", monkeypatch, capsys)
    line = json.loads(out)
    assert rc == 0 and line["error"] is None and line["plan"][0][:2] == ["O-0", "oor"]


def test_missing_graph_file_is_one_line(tmp_path, monkeypatch, capsys):
    rc, out, err = run(["translate", "--graph", str(tmp_path / "nope.json"), "--start", "O1"], "", monkeypatch, capsys)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "does not exist" in err and "Traceback" not in err


def test_unreadable_graph_file_is_one_line(tmp_path, monkeypatch, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    rc, _, err = run(["translate", "--graph", str(bad), "--start", "O1"], "", monkeypatch, capsys)
    assert rc == 2 and err.count("\n") == 1 and "invalid JSON" in err


def test_unknown_start_lists_valid_nodes(graph_file, monkeypatch, capsys):
    rc, out, err = run(["translate", "--graph", str(graph_file), "--start", "O99"], "go\n", monkeypatch, capsys)
    assert rc == 2 and out == ""
    assert "'O99' is not a node" in err and "C1l" in err and err.count("\n") == 1
