"""The networks of the navigational behaviors (paper §III-B, "Reactive behaviors", with memory).

One :class:`NavNet` per behavior family (``oo cf io ch cc oio``, see ``agent.vocabulary.FAMILY_OF``):
a small CNN from a stack of first-person gray images and the subgoal one-hot to velocities
``(vx, vy, omega)`` in the robot frame.

* **Input.**  ``frames`` gray images (the current one first, then older ones; see
  :class:`FrameStack`), 2x2 average-pooled to 80x60 *outside* the learned layers (:func:`pool`),
  normalised by the training set's mean and std (stored in the net as buffers, so a weight file carries
  its own normalisation).  ``frames == 1`` is the paper's memoryless behavior; ``oo`` and ``oio`` start
  anywhere in an office with any heading and see the last frames too (short-term memory: which way it
  has been turning), so that facing a blank wall it keeps turning instead of dithering.
* **Layers.**  Four strided convolutions, batch norm after every one but the last (the paper's recipe),
  ReLU, then a fully connected layer shared by all subgoals and one small output *branch per subgoal*
  (left, right, straight), picked by the one-hot.  Branches make the subgoal change the whole output
  rather than one input among 1280 (conditional imitation learning, Codevilla et al. 2018).
* **Output** is in units of the robot's speed limits (``sim.robot.MAX_*``) and clipped to them by
  :func:`to_command`, so vx, vy and omega weigh the same in the loss.

``arch`` (:meth:`NavNet.arch`) is what ``agent.weights.save_weights`` stores to rebuild the net.
"""
from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from agent.vocabulary import SUBGOALS
from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH, MAX_OMEGA, MAX_VX, MAX_VY

#: velocities are learned in these units (robot frame): output 1.0 = the speed limit
SCALE = np.array([MAX_VX, MAX_VY, MAX_OMEGA], dtype=np.float32)
POOL = 2                                   # input downsampling: 160x120 -> 80x60
IN_H, IN_W = IMAGE_HEIGHT // POOL, IMAGE_WIDTH // POOL


def pool(gray: torch.Tensor) -> torch.Tensor:
    """(..., 120, 160) uint8/float images -> (..., 60, 80) float: mean of each 2x2 block.

    Training pools once (exactly: integer sums / 4, see :func:`pool_sum_u16`); run time pools each frame.
    """
    x = gray.float()
    lead = x.shape[:-2]
    x = F.avg_pool2d(x.reshape(-1, 1, x.shape[-2], x.shape[-1]), POOL)
    return x.reshape(*lead, x.shape[-2], x.shape[-1])


def pool_sum_u16(gray: np.ndarray) -> np.ndarray:
    """(N, 120, 160) uint8 -> (N, 60, 80) uint16 sums of each 2x2 block (exact; /4 gives :func:`pool`)."""
    g = gray.astype(np.uint16)
    return g[:, 0::2, 0::2] + g[:, 1::2, 0::2] + g[:, 0::2, 1::2] + g[:, 1::2, 1::2]


class NavNet(nn.Module):
    """CNN: (B, frames, 60, 80) pooled gray + (B, 3) subgoal one-hot -> (B, 3) scaled velocities."""

    def __init__(self, frames: int = 1, stride: int = 1, width: int = 24, hidden: int = 128) -> None:
        super().__init__()
        if frames < 1 or stride < 1 or width < 1 or hidden < 1:
            raise ValueError("frames, stride, width and hidden must be >= 1")
        self.frames, self.stride, self.width, self.hidden = int(frames), int(stride), int(width), int(hidden)
        w = self.width
        chans = [self.frames, w, w * 4 // 3, w * 2, w * 8 // 3]
        kernels = [5, 3, 3, 3]
        self.convs = nn.ModuleList(
            nn.Conv2d(chans[i], chans[i + 1], kernels[i], stride=2, padding=kernels[i] // 2, bias=(i == 3))
            for i in range(4))
        self.norms = nn.ModuleList(nn.BatchNorm2d(chans[i + 1]) for i in range(3))   # not after the last
        h, wd = IN_H, IN_W
        for _ in range(4):
            h, wd = (h + 1) // 2, (wd + 1) // 2
        self.features = chans[-1] * h * wd
        self.fc = nn.Linear(self.features + len(SUBGOALS), self.hidden)
        self.heads = nn.Linear(self.hidden, 3 * len(SUBGOALS))      # one 3-vector branch per subgoal
        self.register_buffer("mean", torch.tensor(128.0))
        self.register_buffer("std", torch.tensor(64.0))

    def arch(self) -> dict[str, Any]:
        return {"net": "NavNet", "frames": self.frames, "stride": self.stride, "width": self.width,
                "hidden": self.hidden}

    @classmethod
    def from_arch(cls, arch: dict[str, Any]) -> "NavNet":
        if arch.get("net") != "NavNet":
            raise ValueError(f"not a NavNet architecture: {arch.get('net')!r}")
        return cls(int(arch["frames"]), int(arch["stride"]), int(arch["width"]), int(arch["hidden"]))

    def fused(self) -> "NavNet":
        """An inference copy (eval mode) with every BatchNorm folded into its convolution: same outputs,
        less work per frame.  Not for training (its state dict has other keys)."""
        import copy
        net = copy.deepcopy(self).eval()
        with torch.no_grad():
            for i, bn in enumerate(self.norms):
                conv = self.convs[i]
                k = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                new = nn.Conv2d(conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride,
                                conv.padding, bias=True)
                new.weight.copy_(conv.weight * k.view(-1, 1, 1, 1))
                b = conv.bias if conv.bias is not None else torch.zeros_like(bn.running_mean)
                new.bias.copy_((b - bn.running_mean) * k + bn.bias)
                net.convs[i] = new
            net.norms = nn.ModuleList(nn.Identity() for _ in self.norms)
        return net.eval()

    def set_normalisation(self, mean: float, std: float) -> None:
        self.mean.fill_(float(mean))
        self.std.fill_(max(float(std), 1e-3))

    def forward(self, x: torch.Tensor, subgoal: torch.Tensor) -> torch.Tensor:
        """``x``: (B, frames, 60, 80) pooled gray in 0..255; ``subgoal``: (B, 3) one-hot."""
        x = (x - self.mean) / self.std
        for i, conv in enumerate(self.convs):
            x = conv(x)
            if i < len(self.norms):
                x = self.norms[i](x)
            x = F.relu(x)
        f = torch.cat([x.flatten(1), subgoal], dim=1)
        h = F.relu(self.fc(f))
        out = self.heads(h).view(-1, len(SUBGOALS), 3)
        return (out * subgoal.unsqueeze(2)).sum(1)


def to_command(out: np.ndarray) -> tuple[float, float, float]:
    """One scaled network output -> (vx, vy, omega) in m/s, m/s, rad/s, clipped to the robot's limits."""
    v = np.clip(np.asarray(out, dtype=np.float64).reshape(3), -1.0, 1.0) * SCALE
    return float(v[0]), float(v[1]), float(v[2])


class FrameStack:
    """Short-term memory of a behavior: the pooled frames of the last ``(frames - 1) * stride`` steps.

    :meth:`push` takes the current pooled frame and returns the stack ``[now, now - stride, ...]``;
    before enough frames were seen, the missing ones are the first frame after :meth:`reset`
    (as in training, where stacks are padded with an episode's first frame).
    """

    def __init__(self, frames: int, stride: int) -> None:
        self.frames, self.stride = int(frames), int(stride)
        self._past: deque = deque(maxlen=(self.frames - 1) * self.stride + 1)

    def reset(self) -> None:
        self._past.clear()

    def __len__(self) -> int:
        return len(self._past)

    def push(self, frame: torch.Tensor) -> torch.Tensor:
        if not self._past:
            for _ in range(self._past.maxlen):
                self._past.append(frame)
        else:
            self._past.append(frame)
        n = len(self._past)
        return torch.stack([self._past[n - 1 - j * self.stride] for j in range(self.frames)])
