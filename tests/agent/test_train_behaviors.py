"""Training of the navigational behaviors: frame stacks from the same episode, building-level validation,
determinism given a seed, a tiny net that overfits a tiny batch, the weight file, plot and CLI."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from agent.cli import main
from agent.errors import BehavenavError
from agent.models import NavNet
from agent.train_behaviors import CONFIG, MODELS, _batch, load_family, split_buildings, train
from agent.weights import load_weights
from sim.datagen import DatagenConfig, generate_dataset

# 2 cf episodes in 2 eight-office buildings (one shard each): one train and one validation building
TINY = DatagenConfig(behaviors=("cf",), episodes=2, seed=5, maps=2, offices=8, shard_episodes=1, rgb=False)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny-cf")
    generate_dataset(TINY, out, workers=1, progress=False)
    return out


def test_models_cover_every_navigational_family():
    from agent.vocabulary import FAMILY_OF
    assert set(MODELS) == set(FAMILY_OF.values()) == set(CONFIG)
    assert CONFIG["oo"]["frames"] > 1          # oo starts anywhere: it needs memory


def test_stacks_hold_earlier_expert_frames_of_the_same_episode(data):
    d = load_family(data, "cf", frames=3, stride=2)
    n = len(d["kind"])
    assert d["x"].shape == (n, 60, 80) and d["stack"].shape == (n, 3)
    assert np.array_equal(d["stack"][:, 0], np.arange(n))
    for j in (1, 2):
        past = d["stack"][:, j]
        assert (d["kind"][past] == 0).all()                        # expert frames
        assert (d["episode"][past] == d["episode"]).all()
        assert (d["building"][past] == d["building"]).all()
        assert np.array_equal(d["step"][past], np.maximum(d["step"] - 2 * j, 0))   # padded with step 0


def test_validation_buildings_are_held_out(data):
    d = load_family(data, "cf", 1, 1)
    tr, va = split_buildings(d["building"])
    assert tr.any() and va.any()
    assert not set(d["building"][tr]) & set(d["building"][va])


def test_training_is_deterministic_given_the_seed(data, tmp_path):
    kw = dict(width=4, batch=64, progress=False)
    a = train("cf", data, tmp_path / "a", 1, 3, **kw)
    b = train("cf", data, tmp_path / "b", 1, 3, **kw)
    c = train("cf", data, tmp_path / "c", 1, 4, **kw)
    sa, sb, sc = (load_weights(r["weights"], "cf")["state"] for r in (a, b, c))
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert not all(torch.equal(sa[k], sc[k]) for k in sa)


def test_report_weight_file_and_loss_plot(data, tmp_path):
    from PIL import Image
    r = train("cf", data, tmp_path, 2, 0, width=4, batch=64, progress=False)
    for k in ("weights", "loss_plot", "val", "seconds", "val_buildings", "best_epoch"):
        assert k in r
    assert {"loss", "rmse_vx", "rmse_vy", "rmse_omega"} <= set(r["val"])
    ck = load_weights(r["weights"], "cf")
    meta = ck["meta"]
    assert len(meta["train_loss"]) == len(meta["val_loss"]) == 2
    assert not set(meta["train_buildings"]) & set(meta["val_buildings"])
    assert 0 < meta["image_std"] and 0 < meta["image_mean"] < 255
    net = NavNet.from_arch(ck["arch"])
    net.load_state_dict(ck["state"])
    assert float(net.mean) == pytest.approx(meta["image_mean"])
    with Image.open(r["loss_plot"]) as im:
        assert im.size[0] > 100
    assert json.loads((tmp_path / "cf-report.json").read_text())["weights"] == r["weights"]


def test_a_tiny_net_overfits_a_tiny_batch():
    torch.manual_seed(0)
    net = NavNet(frames=2, stride=1, width=4, hidden=16)
    x = torch.rand(16, 2, 60, 80) * 255
    g = torch.eye(3)[torch.arange(16) % 3]
    y = torch.rand(16, 3) * 2 - 1
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    losses = []
    for _ in range(150):
        loss = ((net(x, g) - y) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.05 * losses[0]


def test_binned_omega_loss_learns_a_two_way_choice_without_averaging_it():
    """Same image, labels hard left and hard right (the blank-wall case): MSE learns omega ~ 0, the binned
    head learns both modes and its decoded omega commits to one of them."""
    from agent.train_behaviors import step_loss
    torch.manual_seed(0)
    net = NavNet(frames=1, stride=1, width=4, hidden=16, omega_bins=9)
    x = (torch.rand(1, 1, 60, 80) * 255).repeat(16, 1, 1, 1)
    g = torch.eye(3)[[2] * 16]
    y = torch.zeros(16, 3)
    y[:, 2] = torch.tensor([1.0, -1.0] * 8)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    for _ in range(150):
        loss = step_loss(net, x, g, y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        assert abs(float(net.eval()(x[:1], g[:1])[0, 2])) > 0.9


def test_unknown_model_and_missing_data(tmp_path):
    with pytest.raises(BehavenavError, match="unknown"):
        train("xx", tmp_path, tmp_path, 1, 0)
    with pytest.raises(BehavenavError, match="no manifest"):
        train("cf", tmp_path, tmp_path / "o", 1, 0)


def test_train_cli(data, tmp_path, capsys):
    assert main(["train", "--model", "cf", "--data", str(data), "--out", str(tmp_path), "--epochs", "1"]) == 0
    line = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("{")][-1]
    assert json.loads(line)["model"] == "cf" and (tmp_path / "cf.pt").is_file()


def test_fine_tuning_starts_from_the_given_weights_and_keeps_their_normalisation(data, tmp_path):
    """--init: with a vanishing learning rate the trained weights are the initial ones, the image
    normalisation is theirs (not recomputed from the new data), and the weight file records the start."""
    a = train("cf", data, tmp_path / "a", 1, 0, width=4, batch=64, progress=False)
    start = load_weights(a["weights"], "cf")
    start["state"]["mean"].fill_(42.0)                       # not what these frames would give
    torch.save(start, tmp_path / "start.pt")
    b = train("cf", data, tmp_path / "b", 1, 1, width=4, batch=64, lr=1e-12, init=tmp_path / "start.pt",
              progress=False)
    ck = load_weights(b["weights"], "cf")
    params = [k for k in ck["state"] if k.endswith(".weight") or k.endswith(".bias")]
    assert params and all(torch.allclose(ck["state"][k], start["state"][k], atol=1e-6) for k in params)
    assert float(ck["state"]["mean"]) == 42.0 and ck["meta"]["image_mean"] == 42.0
    assert ck["meta"]["init"] == str(tmp_path / "start.pt")
    fresh = train("cf", data, tmp_path / "c", 1, 1, width=4, batch=64, lr=1e-12, progress=False)
    assert not torch.allclose(load_weights(fresh["weights"], "cf")["state"]["convs.0.weight"],
                              start["state"]["convs.0.weight"])


def test_fine_tuning_from_weights_of_another_shape_or_no_file_is_a_clear_error(data, tmp_path):
    a = train("cf", data, tmp_path / "a", 1, 0, width=4, batch=64, progress=False)
    with pytest.raises(BehavenavError, match=r"cf\.pt has architecture .*--init needs the same one"):
        train("cf", data, tmp_path / "b", 1, 0, width=8, batch=64, init=a["weights"], progress=False)
    with pytest.raises(BehavenavError, match="nothing.pt .*does not exist"):
        train("cf", data, tmp_path / "b", 1, 0, init=tmp_path / "nothing.pt", progress=False)
    assert not (tmp_path / "b").exists()                     # failed before anything was written


def test_train_cli_init_needs_one_model_and_a_model_that_takes_it(data, tmp_path, capsys):
    assert main(["train", "--model", "all", "--data", str(data), "--out", str(tmp_path), "--init", "x.pt"]) != 0
    assert "--init starts one model" in capsys.readouterr().err
    assert main(["train", "--model", "pd", "--data", str(data), "--out", str(tmp_path), "--init", "x.pt"]) != 0
    assert "--init is not supported for pd" in capsys.readouterr().err


def test_mirror_augmentation_flips_image_turns_and_subgoal():
    rng = np.random.default_rng(0)
    d = {"x": rng.integers(0, 1021, (2, 60, 80)).astype(np.uint16), "stack": np.array([[0], [1]]),
         "subgoal": np.array([[1, 0, 0], [0, 0, 1]], np.float32),
         "cmd": np.array([[0.5, 0.2, -0.6], [0.4, -0.1, 0.3]], np.float32)}
    scale = np.ones(3, np.float32)
    x0, g0, y0 = _batch(d, np.array([0, 1]), scale)
    x1, g1, y1 = _batch(d, np.array([0, 1]), scale, np.array([True, False]))
    assert torch.equal(x1[0], x0[0].flip(-1)) and torch.equal(x1[1], x0[1])
    assert g1.tolist() == [[0, 1, 0], [0, 0, 1]]                      # left -> right; straight stays
    assert np.allclose(y1.numpy(), [[0.5, -0.2, 0.6], [0.4, -0.1, 0.3]])


def test_dagger_round_writes_a_dataset_that_training_reads(tmp_path):
    from agent.train_behaviors import dagger
    from agent.weights import save_weights
    torch.manual_seed(0)
    net = NavNet(2, 1, 4, 8)
    save_weights(tmp_path / "cf.pt", "cf", net.arch(), net.state_dict(), {})
    r = dagger("cf", tmp_path, tmp_path / "dagger", 1, seed=3, beta=0.5, maps=2, offices=8, progress=False)
    assert r["runs"] == 1 and r["frames"] > 0
    d = load_family(tmp_path / "dagger", "cf", 2, 1)
    assert len(d["kind"]) == r["frames"] and (d["kind"] == 0).all()
    assert np.array_equal(d["step"], np.arange(len(d["step"])))        # one run, in order
    assert (np.abs(d["cmd"]) <= [1.0, 0.5, 1.5]).all()


def test_oio_also_learns_from_oo_frames_but_needs_its_own(tmp_path):
    from agent.train_behaviors import ALSO_TRAIN_ON, training_behaviors
    assert ALSO_TRAIN_ON["oio"] == ("oo",) and training_behaviors("oio") == ["oio", "ool", "oor"]
    cfg = DatagenConfig(behaviors=("ool", "oio"), episodes=1, seed=5, maps=1, offices=12, shard_episodes=1, rgb=False)
    generate_dataset(cfg, tmp_path / "d", workers=1, progress=False)
    own = load_family(tmp_path / "d", "oio", 1, 1)
    mixed = load_family(tmp_path / "d", "oio", 1, 1, also=True)
    assert own["own"].all() and len(mixed["own"]) > len(own["own"]) == int(mixed["own"].sum())
    g = {tuple(v) for v in mixed["subgoal"][~mixed["own"]]}
    assert g == {(1.0, 0.0, 0.0)}                       # ool frames: the "left" branch, not oio's "straight"
    r = train("oio", tmp_path / "d", tmp_path / "w", 1, 0, width=4, batch=64, progress=False)
    meta = load_weights(r["weights"], "oio")["meta"]
    assert meta["also_trained_on"] == ["oo"] and 0 < meta["own_train_frames"] < meta["train_frames"]
    only_oo = DatagenConfig(behaviors=("ool",), episodes=1, seed=5, maps=1, offices=8, shard_episodes=1, rgb=False)
    generate_dataset(only_oo, tmp_path / "oo", workers=1, progress=False)
    with pytest.raises(BehavenavError, match="no 'oio' frames"):
        load_family(tmp_path / "oo", "oio", 1, 1, also=True)
