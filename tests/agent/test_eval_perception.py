"""`behavenav eval perception` on a tiny setup: the table and the JSON report."""
from __future__ import annotations

import json

import pytest
import torch

from agent.cli import main
from agent.errors import BehavenavError
from agent.perception_models import LMPD_ARCH, PD_ARCH, LandmarkNet, PlaceNet
from agent.weights import save_weights


@pytest.fixture(scope="module")
def weights(tmp_path_factory):
    d = tmp_path_factory.mktemp("w")
    torch.manual_seed(0)
    return (save_weights(d / "pd.pt", "pd", PD_ARCH, PlaceNet(**PD_ARCH).state_dict(), {}),
            save_weights(d / "lmpd.pt", "lmpd", LMPD_ARCH, LandmarkNet(**LMPD_ARCH).state_dict(), {}))


def test_eval_perception_writes_the_json_report(weights, tmp_path, capsys):
    out = tmp_path / "r" / "perception.json"
    rc = main(["eval", "perception", "--buildings", "1", "--offices", "2", "--place-views", "2", "--landmark-views", "1",
               "--pd", str(weights[0]), "--lmpd", str(weights[1]), "--json", str(out), "--quiet", "--seed", "4"])
    assert rc == 0
    table = capsys.readouterr().out
    assert "pd   accuracy" in table and "lmpd accuracy" in table and "false detections" in table
    r = json.loads(out.read_text())
    assert set(r["pd"]) >= {"accuracy", "confusion"} and set(r["lmpd"]) >= {"accuracy", "false_detection_rate"}
    conf = r["pd"]["confusion"]
    assert len(conf) == 3 and all(len(row) == 3 for row in conf)
    assert sum(map(sum, conf)) == r["pd"]["images"] > 0
    assert r["pd"]["accuracy"] == pytest.approx(sum(conf[i][i] for i in range(3)) / r["pd"]["images"])
    # the views binned by the wall ahead are the same views: per type they add up to the confusion's rows,
    # and the bins' correct answers to its diagonal
    per_type = r["pd"]["views_by_type_and_wall_ahead"]
    assert [sum(per_type[c].values()) for c in r["pd"]["classes"]] == [sum(row) for row in conf]
    assert sum(r["pd"]["views_by_wall_ahead"].values()) == r["pd"]["images"]
    right = sum((r["pd"]["accuracy_by_wall_ahead"][k] or 0) * n for k, n in r["pd"]["views_by_wall_ahead"].items())
    assert right == pytest.approx(sum(conf[i][i] for i in range(3)))
    assert "by distance to the wall ahead" in table
    assert 0 <= r["lmpd"]["accuracy"] <= 1 and 0 <= r["lmpd"]["false_detection_rate"] <= 1
    assert r["lmpd"]["images"] > 0 and r["lmpd"]["negatives"] > 0 and r["seed"] == 4
    assert r["lmpd"]["passing_views"] > 0 and 0 <= r["lmpd"]["passing_accuracy"] <= 1
    assert "passing views" in table
    # a view answered with its most visible picture has that picture in view: the looser figure is >=
    assert r["lmpd"]["accuracy"] <= r["lmpd"]["accuracy_any_picture_in_view"] <= 1
    assert "any written picture in view" in table
    # views with the picture cut by the frame's edge and the others are the accuracy's views, split
    lm = r["lmpd"]
    edge, inside = lm["views_picture_at_frame_edge"], lm["images"] - lm["views_picture_at_frame_edge"]
    assert 0 <= edge <= lm["images"]
    right = (lm["accuracy_picture_at_frame_edge"] or 0) * edge + (lm["accuracy_picture_inside_frame"] or 0) * inside
    assert right == pytest.approx(lm["accuracy"] * lm["images"])
    assert "frame's edge" in table


def test_eval_perception_errors(weights, tmp_path, capsys):
    assert main(["eval", "perception", "--buildings", "1", "--pd", str(tmp_path / "none.pt"),
                 "--lmpd", str(weights[1]), "--quiet"]) == 2
    assert "none.pt" in capsys.readouterr().err
    with pytest.raises(BehavenavError, match="--buildings"):
        from agent.eval_perception import evaluate
        evaluate(0, pd_weights=weights[0], lmpd_weights=weights[1])
    with pytest.raises(BehavenavError, match="--passing-views"):
        from agent.eval_perception import evaluate
        evaluate(1, pd_weights=weights[0], lmpd_weights=weights[1], passing_views=-1)


def test_eval_perception_draws_every_misclassified_view(weights, tmp_path, capsys):
    """--png-dir: one tile per wrong pd answer and per wrongly answered picture view (untrained weights
    get plenty of both), six to a row."""
    from PIL import Image
    from agent.eval_perception import SHEET_COLUMNS, SHEET_MAX
    out = tmp_path / "r.json"
    rc = main(["eval", "perception", "--buildings", "1", "--offices", "2", "--place-views", "2", "--landmark-views", "1",
               "--pd", str(weights[0]), "--lmpd", str(weights[1]), "--json", str(out), "--quiet", "--seed", "4",
               "--png-dir", str(tmp_path / "fails")])
    assert rc == 0
    assert "pd failures drawn in" in capsys.readouterr().out
    r = json.loads(out.read_text())
    wrong = {"pd": r["pd"]["images"] - sum(r["pd"]["confusion"][i][i] for i in range(3)),
             "lmpd": round(r["lmpd"]["images"] * (1 - r["lmpd"]["accuracy"]))}
    assert wrong["pd"] > 0 and wrong["lmpd"] > 0
    for name, n in wrong.items():
        with Image.open(tmp_path / "fails" / f"{name}-failures.png") as im:
            w, h = im.size
        assert r["pngs"][name]["wrong"] == n and r["pngs"][name]["drawn"] == min(n, SHEET_MAX)
        n = min(n, SHEET_MAX)
        cols = min(SHEET_COLUMNS, n)
        tw = (w - 4) // cols - 4
        th = tw * 120 // 160 + 6 + 48
        assert tw == 320 and h == -(-n // cols) * (th + 4) + 4, name
    assert set(r["pngs"]) == {"pd", "lmpd"}


def test_a_picture_is_cut_by_the_frame_when_its_box_touches_the_border():
    import numpy as np
    from agent.train_perception import _at_frame_edge
    from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH
    boxes = np.array([[0, 10, 20, 30], [5, 5, IMAGE_WIDTH, 30], [5, 5, 20, IMAGE_HEIGHT], [3, 0, 9, 9],
                      [1, 1, IMAGE_WIDTH - 1, IMAGE_HEIGHT - 1]])
    assert _at_frame_edge(boxes).tolist() == [True, True, True, True, False]
