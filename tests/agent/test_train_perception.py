"""Perception data (targeted views, held-out designs), training through `behavenav train`, plots and
determinism, on a tiny setup."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from agent.cli import main
from agent.errors import BehavenavError
from agent.train_perception import (HELD_OUT_DESIGNS, MODELS, TRAIN_DESIGNS, VAL_DESIGNS, free_ahead,
                                    make_perception_data, perception_building, read_perception_data,
                                    region_targets)
from agent.weights import load_weights
from sim.splits import building_seed


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    out = tmp_path_factory.mktemp("percdata")
    make_perception_data(out, buildings=1, val_buildings=1, offices=2, place_views=3, landmark_views=1,
                         progress=False)
    return out


def test_design_splits_are_disjoint_and_cover_the_pool():
    a, b, c = set(TRAIN_DESIGNS), set(VAL_DESIGNS), set(HELD_OUT_DESIGNS)
    assert not (a & b) and not (a & c) and b == c
    assert len(a | c) == 1024 and all(d % 5 == 0 for d in c) and len(c) == 205


@pytest.mark.parametrize("split,pool", [("train", TRAIN_DESIGNS), ("val", VAL_DESIGNS), ("eval", HELD_OUT_DESIGNS)])
def test_buildings_only_show_designs_of_their_split(split, pool):
    plan = perception_building(building_seed(split, 2), split)
    designs = [lm.design for lm in plan.landmarks]
    assert set(designs) <= set(pool) and len(set(designs)) == len(designs)
    again = perception_building(building_seed(split, 2), split)
    assert [lm.design for lm in again.landmarks] == designs     # deterministic


def test_data_folder(tiny_data):
    m = json.loads((tiny_data / "manifest.json").read_text())
    assert m["complete"] and [b["split"] for b in m["buildings"]] == ["train", "val"]
    (b,) = read_perception_data(tiny_data, "train")
    n = len(b["kind"])
    assert b["rgb"].shape == (n, 120, 160, 3) and b["rgb"].dtype == np.uint8
    assert set(np.unique(b["kind"])) == {0, 1, 2, 3, 4}
    # labels: pictures seen have a box inside the image; hidden-picture views show none
    seen = b["landmark"] >= 0
    assert np.all(b["landmark_box"][seen, 2] > b["landmark_box"][seen, 0])
    assert np.all(b["landmark_total"][b["kind"] == 2] == 0)
    assert np.all(b["landmark_pixels"][b["kind"] == 3] >= 200)
    assert set(b["design"][seen]) <= set(TRAIN_DESIGNS)
    # every picture with 100 px in view is listed, the most visible one among them when it has 100 px
    listed = [set(v.split(",")) - {""} for v in b["places_in_view"]]
    big = b["landmark_pixels"] >= 100
    assert big.any() and all(str(p) in v for p, v, k in zip(b["landmark_place"], listed, big) if k)
    assert all(not v for v, t in zip(listed, b["landmark_total"]) if t < 100)
    with pytest.raises(BehavenavError, match="no eval buildings"):
        read_perception_data(tiny_data, "eval")


def test_passing_views_look_along_the_wall_and_leave_the_other_views_alone():
    from agent.train_perception import PASS_KIND, render_building_views
    plan = perception_building(building_seed("train", 3), "train", offices=2)
    without = render_building_views(plan, 7, place_views=2, landmark_views=1, passing_views=0)
    full = render_building_views(plan, 7, place_views=2, landmark_views=1, passing_views=3)
    other = full["kind"] != PASS_KIND
    assert PASS_KIND not in without["kind"] and (~other).sum() >= len(plan.landmarks)
    for k in ("pose", "landmark", "kind", "landmark_pixels"):
        assert np.array_equal(without[k], full[k][other]), k
    by_id = {lm.id: lm for lm in plan.landmarks}
    for pose, lid, n in zip(full["pose"][~other], full["target"][~other], full["landmark_pixels"][~other]):
        lm = by_id[int(lid)]
        v = np.array([pose[0] - lm.x, pose[1] - lm.y])
        off_normal = np.degrees(np.arccos(np.dot(v, lm.normal) / np.linalg.norm(v)))
        heading = np.array([np.cos(pose[2]), np.sin(pose[2])])
        assert 30 <= off_normal <= 90 and n >= 30       # steep, yet the picture is in view
        assert np.dot(heading, -v) > 0                   # looking towards it, along the wall


def test_edge_views_cut_the_picture_at_the_frame_and_leave_the_other_views_alone():
    from agent.train_perception import _at_frame_edge, render_building_views
    plan = perception_building(building_seed("train", 3), "train", offices=2)
    without = render_building_views(plan, 7, place_views=2, landmark_views=1, passing_views=1)
    full = render_building_views(plan, 7, place_views=2, landmark_views=1, passing_views=1, edge_views=2)
    n = len(without["kind"])
    for k in ("pose", "landmark", "kind", "landmark_pixels"):
        assert np.array_equal(without[k], full[k][:n]), k
    extra = slice(n, None)
    assert len(full["kind"]) - n >= len(plan.landmarks) and set(full["kind"][extra].tolist()) == {1}
    # each is aimed at its picture, the most visible one, and most have it cut by the left or right edge
    assert np.array_equal(full["landmark"][extra], full["target"][extra])
    assert (full["landmark_pixels"][extra] >= 30).all() and _at_frame_edge(full["landmark_box"][extra]).mean() > 0.7


def test_a_datagen_folder_is_refused_with_a_hint(tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps({"format": "behavenav-datagen", "version": 1}))
    with pytest.raises(BehavenavError, match="make-data"):
        read_perception_data(tmp_path, "train")
    with pytest.raises(BehavenavError, match="no manifest.json"):
        read_perception_data(tmp_path / "nothing", "train")


def test_region_targets():
    frac, best = region_targets(np.array([[16, 15, 32, 30], [-1, -1, -1, -1], [150, 100, 170, 130]]), (8, 10))
    assert best[0] == 1 * 10 + 1 and frac[0, 11] == pytest.approx(1.0) and frac[0].sum() == pytest.approx(1.0)
    assert best[1] == -1 and frac[1].sum() == 0
    assert best[2] == 7 * 10 + 9          # rows 105-120 overlap most; clipped to the image


def test_free_ahead():
    boxes = np.array([[2.0, -1.0, 2.1, 1.0]])       # a wall 2 m east
    assert free_ahead(boxes, 0, 0, 0.0) == pytest.approx(2.0)
    assert free_ahead(boxes, 0, 0, np.pi) == 20.0
    assert free_ahead(boxes, 0, 0, np.pi / 2) == 20.0


def test_train_both_models_through_the_cli(tiny_data, tmp_path, capsys):
    assert MODELS == ("pd", "lmpd")
    for model in MODELS:
        assert main(["train", "--model", model, "--data", str(tiny_data), "--out", str(tmp_path), "--epochs", "1"]) == 0
        report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert report["model"] == model and report["weights"] == str(tmp_path / f"{model}.pt")
        assert 0.0 <= report["validation"]["accuracy"] <= 1.0 and report["seconds"] >= 0
        assert (tmp_path / f"{model}-loss.png").stat().st_size > 0
        ckpt = load_weights(tmp_path / f"{model}.pt", model)
        assert ckpt["meta"]["validation"] == report["validation"]
    assert "false_detection_rate" in json.loads(json.dumps(load_weights(tmp_path / "lmpd.pt", "lmpd")["meta"]))["validation"]
    assert main(["train", "--model", "pd", "--data", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "not a perception data folder" in capsys.readouterr().err


def test_training_is_deterministic(tiny_data, tmp_path):
    from agent.train_perception import train_pd
    a = train_pd(tiny_data, tmp_path / "a", 1, 3, progress=False)
    b = train_pd(tiny_data, tmp_path / "b", 1, 3, progress=False)
    sa, sb = load_weights(a["weights"], "pd")["state"], load_weights(b["weights"], "pd")["state"]
    assert all(torch.equal(sa[k], sb[k]) for k in sa)


def test_lmpd_training_continues_from_a_weight_file(tiny_data, tmp_path):
    from agent.train_perception import train_lmpd
    a = train_lmpd(tiny_data, tmp_path / "a", 1, 0, progress=False, steps_per_epoch=2)
    b = train_lmpd(tiny_data, tmp_path / "b", 1, 0, progress=False, steps_per_epoch=1, init=a["weights"],
                   teacher=0.0, lr=1e-4)
    ca, cb = load_weights(a["weights"], "lmpd"), load_weights(b["weights"], "lmpd")
    assert cb["arch"] == ca["arch"] and cb["meta"]["init"] == a["weights"]
    assert torch.equal(ca["state"]["norm.mean"], cb["state"]["norm.mean"])         # normalisation kept
    assert not torch.equal(ca["state"]["key.weight"], cb["state"]["key.weight"])   # and trained further


def test_train_cli_continues_lmpd_from_init_without_teacher_forcing(tiny_data, tmp_path, capsys):
    from agent.train_perception import train_lmpd
    a = train_lmpd(tiny_data, tmp_path / "a", 1, 0, progress=False, steps_per_epoch=2)
    assert main(["train", "--model", "lmpd", "--data", str(tiny_data), "--out", str(tmp_path / "b"),
                 "--epochs", "1", "--init", a["weights"]]) == 0
    meta = load_weights(tmp_path / "b" / "lmpd.pt", "lmpd")["meta"]
    assert meta["init"] == a["weights"] and meta["teacher"] == 0.0
    assert meta["command"].endswith(f"--init {a['weights']}")


def test_sibling_designs_share_colours_in_small_groups():
    from collections import Counter
    from agent.train_perception import sibling_designs
    from sim.landmark_designs import design_factors
    rng = np.random.default_rng(0)
    designs = sibling_designs(rng, TRAIN_DESIGNS, 40, share=0.7)
    assert len(set(designs)) == 40 and set(designs) <= set(TRAIN_DESIGNS)
    groups = Counter(design_factors(d)[:2] for d in designs)
    shared = sum(n for n in groups.values() if n > 1)
    assert shared >= 20                       # at random, 40 of 56 colour pairs share far fewer
    plain = Counter(design_factors(d)[:2] for d in sibling_designs(np.random.default_rng(0), TRAIN_DESIGNS, 40, 0.0))
    assert sum(n for n in plain.values() if n > 1) < shared


def test_sibling_share_only_changes_training_buildings():
    seed = building_seed("train", 2)
    plain = [lm.design for lm in perception_building(seed, "train").landmarks]
    sib = [lm.design for lm in perception_building(seed, "train", sibling_share=0.7).landmarks]
    assert plain != sib and len(set(sib)) == len(sib) and set(sib) <= set(TRAIN_DESIGNS)
    vseed = building_seed("val", 2)
    assert ([lm.design for lm in perception_building(vseed, "val", sibling_share=0.7).landmarks]
            == [lm.design for lm in perception_building(vseed, "val").landmarks])
