"""Run-time behaviors: loading weight files (missing, truncated, incompatible: clear errors naming the
file), acting on images within the robot's limits, and the frame memory that reset() clears."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from agent.behaviors import Behavior, load_behavior, load_net, weight_path
from agent.errors import BehavenavError
from agent.models import NavNet
from agent.weights import save_weights, shipped
from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH, MAX_OMEGA, MAX_VX, MAX_VY


def _save(folder, family="oo", frames=3, stride=2, width=4, big=False):
    torch.manual_seed(1)
    net = NavNet(frames, stride, width, 8)
    if big:
        with torch.no_grad():
            net.heads.bias.copy_(torch.linspace(-3, 3, 9))     # outputs beyond the limits
    return save_weights(folder / f"{family}.pt", family, net.arch(), net.state_dict(), {"note": "test"})


def _images(n, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.integers(0, 256, (IMAGE_HEIGHT, IMAGE_WIDTH), dtype=np.uint8) for _ in range(n)]


def test_default_is_the_shipped_file_and_a_folder_means_family_pt(tmp_path):
    assert weight_path("oo") == shipped("oo")
    assert weight_path("oo", tmp_path) == tmp_path / "oo.pt"
    assert weight_path("oo", tmp_path / "x.pt") == tmp_path / "x.pt"


def test_missing_weight_file_names_the_file(tmp_path):
    with pytest.raises(BehavenavError, match=str(tmp_path / "cf.pt")):
        load_behavior("cf", tmp_path)


def test_truncated_weight_file_names_the_file(tmp_path):
    path = _save(tmp_path, "cf", frames=1, stride=1)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(BehavenavError, match="truncated") as e:
        load_behavior("cf", tmp_path)
    assert str(path) in str(e.value)


def test_incompatible_weight_files_name_the_file(tmp_path):
    path = _save(tmp_path, "cf", frames=1, stride=1)
    ck = torch.load(path, weights_only=True)
    ck["state"]["fc.weight"] = torch.zeros(3, 3)            # does not fit the arch
    torch.save(ck, path)
    with pytest.raises(BehavenavError, match="does not fit") as e:
        load_behavior("cf", tmp_path)
    assert str(path) in str(e.value)
    other = _save(tmp_path / "o", "io", frames=1, stride=1)
    other.rename(tmp_path / "o" / "ch.pt")                   # holds model io, asked for ch
    with pytest.raises(BehavenavError, match="holds model 'io'"):
        load_behavior("chl", tmp_path / "o")
    ck["arch"] = {"net": "Unknown"}
    ck["state"] = {}
    torch.save(ck, tmp_path / "cc.pt")
    with pytest.raises(BehavenavError, match=str(tmp_path / "cc.pt")):
        load_behavior("ccl", tmp_path)


def test_act_gives_velocities_within_the_limits(tmp_path):
    _save(tmp_path, big=True)
    b = load_behavior("oor", tmp_path)
    assert b.family == "oo" and b.subgoal.tolist() == [[0.0, 1.0, 0.0]]
    for img in _images(4):
        vx, vy, om = b.act(img)
        assert isinstance(vx, float) and abs(vx) <= MAX_VX and abs(vy) <= MAX_VY and abs(om) <= MAX_OMEGA
    with pytest.raises(BehavenavError, match="120x160"):
        b.act(np.zeros((60, 80), np.uint8))


def test_memory_changes_the_output_and_reset_forgets_it(tmp_path):
    _save(tmp_path, frames=3, stride=1)
    b = load_behavior("ool", tmp_path)
    imgs = _images(4)
    first = [b.act(i) for i in imgs]
    # the same last image after another history gives another command: the stack is memory
    b.reset()
    b.act(imgs[0])
    other = b.act(imgs[3])
    assert other != first[3]
    b.reset()
    assert len(b.memory) == 0
    again = [b.act(i) for i in imgs]
    assert again == first


def test_nets_are_shared_between_behaviors_of_a_family(tmp_path):
    _save(tmp_path)
    a, b = load_behavior("ool", tmp_path), load_behavior("oor", tmp_path)
    assert a.net is b.net and a.memory is not b.memory
    assert isinstance(a, Behavior) and load_net("oo", tmp_path)[0] is a.net


def test_every_shipped_weight_file_loads_and_acts():
    """Weight files written before a change of NavNet (e.g. omega bins) must still load."""
    from agent.behaviors import load_behavior
    from agent.vocabulary import BEHAVIORS
    img = np.zeros((120, 160), np.uint8)
    for name in BEHAVIORS:
        b = load_behavior(name)
        b.reset()
        assert len(b.act(img)) == 3
