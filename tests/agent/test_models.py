"""NavNet shapes, normalisation, subgoal branches, output scaling and the frame-stack memory."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from agent.models import IN_H, IN_W, SCALE, FrameStack, NavNet, choose_omega, decode_omega, pool, pool_sum_u16, to_command, two_hot
from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH, MAX_OMEGA, MAX_VX, MAX_VY


def _net(frames=1, stride=1, width=4, hidden=8, seed=0):
    torch.manual_seed(seed)
    return NavNet(frames, stride, width, hidden).eval()


def test_shapes_single_and_stacked_frames():
    for frames in (1, 3):
        net = _net(frames)
        x = torch.rand(5, frames, IN_H, IN_W) * 255
        g = torch.eye(3)[[0, 1, 2, 0, 1]]
        assert net(x, g).shape == (5, 3)
    assert (IN_H, IN_W) == (IMAGE_HEIGHT // 2, IMAGE_WIDTH // 2)


def test_pool_is_the_exact_2x2_mean_and_matches_training_sums():
    rng = np.random.default_rng(0)
    gray = rng.integers(0, 256, (2, IMAGE_HEIGHT, IMAGE_WIDTH), dtype=np.uint8)
    p = pool(torch.from_numpy(gray))
    assert p.shape == (2, IN_H, IN_W)
    assert torch.equal(p, torch.from_numpy(pool_sum_u16(gray).astype(np.float32)) / 4.0)
    assert float(p[0, 0, 0]) == pytest.approx(gray[0, :2, :2].astype(float).mean())


def test_normalisation_uses_the_stored_mean_and_std():
    net = _net()
    x = torch.rand(4, 1, IN_H, IN_W) * 255
    g = torch.eye(3)[[0, 1, 2, 2]]
    net.set_normalisation(100.0, 40.0)
    a = net(x, g)
    net.set_normalisation(0.0, 1.0)
    b = net((x - 100.0) / 40.0, g)
    assert torch.allclose(a, b, atol=1e-5)
    assert float(net.state_dict()["mean"]) == 0.0       # carried in the weight file


def test_the_subgoal_picks_a_branch():
    net = _net()
    x = torch.rand(1, 1, IN_H, IN_W).repeat(3, 1, 1, 1) * 255
    out = net(x, torch.eye(3))
    assert not torch.allclose(out[0], out[1]) and not torch.allclose(out[1], out[2])


def test_arch_round_trip_and_bad_arch():
    net = _net(4, 3, 6, 10)
    again = NavNet.from_arch(net.arch())
    again.load_state_dict(net.state_dict())
    assert again.arch() == net.arch() == {"net": "NavNet", "frames": 4, "stride": 3, "width": 6, "hidden": 10,
                                          "omega_bins": 0}
    with pytest.raises(ValueError):
        NavNet.from_arch({"net": "Other"})
    old = {"net": "NavNet", "frames": 1, "stride": 1, "width": 4, "hidden": 8}      # weight files before bins
    assert NavNet.from_arch(old).omega_bins == 0
    binned = NavNet(2, 1, 4, 8, omega_bins=7)
    assert NavNet.from_arch(binned.arch()).omega_bins == 7
    with pytest.raises(ValueError):
        NavNet(1, 1, 4, 8, omega_bins=1)


def test_two_hot_labels_average_to_omega_and_decode_back():
    centres = torch.linspace(-1, 1, 15)
    omega = torch.tensor([-1.0, -0.61, 0.0, 0.33, 0.999, 1.0, 1.7])
    t = two_hot(omega, centres)
    assert torch.allclose(t.sum(1), torch.ones(len(omega)))
    assert torch.allclose((t * centres).sum(1), omega.clamp(-1, 1), atol=1e-6)
    assert ((t > 0).sum(1) <= 2).all()
    assert torch.allclose(decode_omega(torch.log(t + 1e-12), centres), omega.clamp(-1, 1), atol=1e-5)


def test_a_two_way_choice_decodes_to_one_way_not_to_zero():
    """Turn hard left or hard right, nearly equally likely: the mean would be ~0 (the deadlock), the mode
    is one of them."""
    centres = torch.linspace(-1, 1, 15)
    logits = torch.full((2, 15), -20.0)
    logits[0, 0], logits[0, -1] = 0.0, 0.1
    logits[1, 0], logits[1, -1] = 0.1, 0.0
    got = decode_omega(logits, centres)
    assert got[0] > 0.95 and got[1] < -0.95


def test_binned_net_outputs_velocities_and_fuses():
    torch.manual_seed(0)
    net = NavNet(2, 1, 4, 8, omega_bins=9).eval()
    x = torch.rand(3, 2, IN_H, IN_W) * 255
    g = torch.eye(3)
    out = net(x, g)
    assert out.shape == (3, 3) and (out[:, 2].abs() <= 1.0).all()
    assert net.branch(x, g).shape == (3, 2 + 9)
    assert torch.allclose(net.fused()(x, g), out, atol=1e-5)


def test_to_command_scales_and_clips_to_the_robot_limits():
    assert to_command(np.array([0.5, -0.5, 0.2])) == pytest.approx((0.5 * MAX_VX, -0.5 * MAX_VY, 0.2 * MAX_OMEGA))
    assert to_command(np.array([3.0, -3.0, 9.0])) == pytest.approx((MAX_VX, -MAX_VY, MAX_OMEGA))
    assert SCALE.tolist() == pytest.approx([MAX_VX, MAX_VY, MAX_OMEGA])


def test_frame_stack_pads_with_the_first_frame_then_strides_and_resets():
    fs = FrameStack(frames=3, stride=2)
    frames = [torch.full((2, 2), float(i)) for i in range(10)]
    first = fs.push(frames[0])
    assert first.shape == (3, 2, 2) and [float(f[0, 0]) for f in first] == [0, 0, 0]
    got = [fs.push(f) for f in frames[1:6]]
    assert [float(f[0, 0]) for f in got[0]] == [1, 0, 0]
    assert [float(f[0, 0]) for f in got[-1]] == [5, 3, 1]        # now, now-2, now-4
    fs.reset()
    assert len(fs) == 0
    assert [float(f[0, 0]) for f in fs.push(frames[7])] == [7, 7, 7]


def test_fused_net_gives_the_same_outputs():
    net = _net(2, 1, 6, 8)
    net.train()
    for _ in range(3):                          # give batch norm some running statistics
        net(torch.rand(8, 2, IN_H, IN_W) * 255, torch.eye(3)[torch.arange(8) % 3])
    net.eval()
    x, g = torch.rand(4, 2, IN_H, IN_W) * 255, torch.eye(3)[[0, 1, 2, 1]]
    with torch.no_grad():
        assert torch.allclose(net(x, g), net.fused()(x, g), atol=1e-4)
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in net.fused().modules())


def test_run_time_omega_sticks_to_the_way_it_turns_until_that_way_is_unlikely():
    centres = np.linspace(-1, 1, 15)
    z = np.full(15, -20.0)
    z[0], z[-1] = 0.0, 0.3                                  # right a bit more likely than left
    assert choose_omega(z, centres) > 0.95                  # no memory: the most likely way
    assert choose_omega(z, centres, previous=-0.8) < -0.95  # turning left already: keep turning left
    z[0] = -3.0                                             # left has become unlikely: give it up
    assert choose_omega(z, centres, previous=-0.8) > 0.95
    one = np.full(15, -20.0)
    one[9] = 0.0
    assert choose_omega(one, centres, previous=-1.0) == pytest.approx(centres[9], abs=1e-6)


def test_a_binned_behavior_remembers_its_turn_and_forgets_it_on_reset():
    from agent.behaviors import Behavior
    torch.manual_seed(0)
    net = NavNet(1, 1, 4, 8, omega_bins=9).eval()
    b = Behavior("oor", net.fused())
    img = np.zeros((IMAGE_HEIGHT, IMAGE_WIDTH), np.uint8)
    first = b.act(img)
    assert b._omega is not None and abs(first[2]) <= MAX_OMEGA
    b.reset()
    assert b._omega is None