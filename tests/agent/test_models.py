"""NavNet shapes, normalisation, subgoal branches, output scaling and the frame-stack memory."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from agent.models import IN_H, IN_W, SCALE, FrameStack, NavNet, pool, pool_sum_u16, to_command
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
    assert again.arch() == net.arch() == {"net": "NavNet", "frames": 4, "stride": 3, "width": 6, "hidden": 10}
    with pytest.raises(ValueError):
        NavNet.from_arch({"net": "Other"})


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
