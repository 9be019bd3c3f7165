"""`behavenav eval behaviors`: one closed-loop trial of a tiny model on an eval building writes the
table and the JSON with the required keys; bad names and missing weights are clear errors."""
from __future__ import annotations

import json

import pytest
import torch

from agent.cli import main
from agent.eval_behaviors import format_table, trial_jobs
from agent.models import NavNet
from agent.weights import save_weights
from sim.splits import split_of


@pytest.fixture()
def weights(tmp_path):
    torch.manual_seed(0)
    net = NavNet(1, 1, 4, 8)
    save_weights(tmp_path / "cf.pt", "cf", net.arch(), net.state_dict(), {})
    return tmp_path


def test_eval_cli_writes_the_json(weights, tmp_path, capsys):
    out = tmp_path / "res.json"
    rc = main(["eval", "behaviors", "--behavior", "cf", "--trials", "1", "--weights", str(weights),
               "--json", str(out), "--buildings", "2", "--offices", "8", "--quiet", "--png-dir", str(tmp_path / "png")])
    assert rc == 0
    res = json.loads(out.read_text())
    assert set(res["behaviors"]) == {"cf"}
    r = res["behaviors"]["cf"]
    assert r["trials"] == 1 and r["success"] in (0, 1)
    t = res["trials"][0]
    assert split_of(t["building"]) == "eval" and t["steps"] >= 1 and t["steps"] <= t["limit"]
    text = capsys.readouterr().out
    assert "cf" in text and "paper" in text
    assert len(t["path"]) == t["steps"] + 1 and len(t["goal"]) == 3
    pngs = sorted((tmp_path / "png").glob("*.png"))                 # one picture per failed trial
    assert len(pngs) == sum(not r["success"] for r in res["trials"])


def test_failure_pictures_show_the_trajectory(tmp_path):
    from PIL import Image
    from agent.eval_behaviors import _plan, failure_pngs
    from sim.splits import building_seed
    b = building_seed("eval", 0)
    plan = _plan(b, 8)[0]
    o = plan.offices[0]
    x, y = (o.rect.x0 + o.rect.x1) / 2, (o.rect.y0 + o.rect.y1) / 2
    trial = {"success": False, "behavior": "oor", "index": 3, "building": b, "offices": 8, "edge": ["O1", "EO1r"],
             "steps": 2, "collisions": 0, "start": [x, y, 0.0], "goal": [x + 1, y, 0.0],
             "path": [(x, y), (x + 0.2, y), (x + 0.4, y)]}
    (png,) = failure_pngs([trial, {**trial, "success": True, "index": 4}], tmp_path)
    assert png.name == "oor-003.png"
    with Image.open(png) as im:
        assert 100 < im.width < 2000 and im.height > 100


def test_trials_cycle_over_a_familys_behaviors_on_eval_buildings():
    jobs = trial_jobs(["oo", "oor"], 4, 0, 2, 8)
    assert [j["behavior"] for j in jobs] == ["ool", "oor", "ool", "oor"] + ["oor"] * 4
    assert all(split_of(j["building"]) == "eval" for j in jobs)
    assert jobs == trial_jobs(["oo", "oor"], 4, 0, 2, 8)
    val = trial_jobs(["oo"], 4, 0, 2, 8, split="val")              # for tuning: other buildings
    assert all(split_of(j["building"]) == "val" for j in val)
    from sim.episodes import IO_HANDOVER, IO_WIDE
    assert trial_jobs(["io"], 2, 0, 2, 8)[0]["io_window"] == list(IO_HANDOVER)   # where cf hands over
    assert trial_jobs(["io"], 2, 0, 2, 8, io_starts="wide")[0]["io_window"] == list(IO_WIDE)


def test_table_lists_the_paper_figure():
    text = format_table({"behaviors": {"oo": {"trials": 10, "success": 9}}})
    assert "oo" in text and "90" in text and "67" in text


def test_unknown_behavior_and_missing_weights(tmp_path, capsys):
    assert main(["eval", "behaviors", "--behavior", "zz", "--trials", "1", "--quiet"]) == 2
    assert "unknown behavior" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:                              # argparse: the choices are listed
        main(["eval", "behaviors", "--behavior", "io", "--trials", "1", "--io-starts", "far", "--quiet"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and "--io-starts" in err and "handover" in err and "wide" in err
    assert main(["eval", "behaviors", "--behavior", "io", "--trials", "1", "--weights", str(tmp_path), "--quiet"]) == 2
    assert str(tmp_path / "io.pt") in capsys.readouterr().err
