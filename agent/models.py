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
* **Turning as a choice** (``omega_bins > 0``, used by ``oo``/``oio``): omega is a distribution over
  ``omega_bins`` evenly spaced values (trained with cross-entropy on a two-hot label) and run time takes
  the mean of the most likely bin and its neighbours.  Facing a blank wall with the door behind, the
  expert turns left or right depending on geometry the camera cannot see (and mirror augmentation makes
  the two exactly equally likely): a regressed omega averages them to zero and the robot deadlocks, a
  chosen mode commits to one way, and the frame stack then keeps it turning that way.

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

    def __init__(self, frames: int = 1, stride: int = 1, width: int = 24, hidden: int = 128,
                 omega_bins: int = 0) -> None:
        super().__init__()
        if frames < 1 or stride < 1 or width < 1 or hidden < 1:
            raise ValueError("frames, stride, width and hidden must be >= 1")
        if omega_bins < 0 or omega_bins == 1:
            raise ValueError("omega_bins must be 0 (regressed omega) or >= 2")
        self.frames, self.stride, self.width, self.hidden = int(frames), int(stride), int(width), int(hidden)
        self.omega_bins = int(omega_bins)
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
        self.outs = 3 if not self.omega_bins else 2 + self.omega_bins    # per subgoal branch
        self.heads = nn.Linear(self.hidden, self.outs * len(SUBGOALS))   # one branch per subgoal
        if self.omega_bins:          # only then: weight files of regressed-omega nets have no such key
            self.register_buffer("centres", torch.linspace(-1.0, 1.0, self.omega_bins))
        else:
            self.centres = None
        self.register_buffer("mean", torch.tensor(128.0))
        self.register_buffer("std", torch.tensor(64.0))

    def arch(self) -> dict[str, Any]:
        return {"net": "NavNet", "frames": self.frames, "stride": self.stride, "width": self.width,
                "hidden": self.hidden, "omega_bins": self.omega_bins}

    @classmethod
    def from_arch(cls, arch: dict[str, Any]) -> "NavNet":
        if arch.get("net") != "NavNet":
            raise ValueError(f"not a NavNet architecture: {arch.get('net')!r}")
        return cls(int(arch["frames"]), int(arch["stride"]), int(arch["width"]), int(arch["hidden"]),
                   int(arch.get("omega_bins", 0)))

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
        """``x``: (B, frames, 60, 80) pooled gray in 0..255; ``subgoal``: (B, 3) one-hot -> (B, 3) scaled
        velocities (omega decoded from its bins when ``omega_bins``)."""
        out = self.branch(x, subgoal)
        if not self.omega_bins:
            return out
        return torch.cat([out[:, :2], decode_omega(out[:, 2:], self.centres).unsqueeze(1)], dim=1)

    def branch(self, x: torch.Tensor, subgoal: torch.Tensor) -> torch.Tensor:
        """(B, outs) raw outputs of the subgoal's branch: (vx, vy, omega), or (vx, vy, omega logits...)."""
        x = (x - self.mean) / self.std
        for i, conv in enumerate(self.convs):
            x = conv(x)
            if i < len(self.norms):
                x = self.norms[i](x)
            x = F.relu(x)
        f = torch.cat([x.flatten(1), subgoal], dim=1)
        h = F.relu(self.fc(f))
        out = self.heads(h).view(-1, len(SUBGOALS), self.outs)
        return (out * subgoal.unsqueeze(2)).sum(1)


def decode_omega(logits: torch.Tensor, centres: torch.Tensor) -> torch.Tensor:
    """(B, bins) logits -> (B,) omega: probability-weighted mean of the most likely bin and its two
    neighbours (one mode, not the mean of all: see the module docstring)."""
    p = torch.softmax(logits, dim=1)
    k = p.argmax(dim=1, keepdim=True)
    idx = torch.arange(p.shape[1], device=p.device).unsqueeze(0)
    w = p * ((idx - k).abs() <= 1)
    return (w * centres).sum(1) / w.sum(1).clamp_min(1e-9)


#: a mode of the omega distribution stays chosen while its mass is at least this fraction of the top one's
KEEP_MODE = 0.4
#: per family, where validation buildings preferred another value (``behavenav eval behaviors --split val
#: --behavior oo --trials 100``: keep 0.4 -> 98, 0.2 -> 100, 0.1 -> 100; oio: 0.4 -> 96, 0.2 -> 94)
KEEP_MODE_OF = {"oo": 0.2}


def choose_omega(logits: np.ndarray, centres: np.ndarray, previous: float | None = None,
                 keep: float = KEEP_MODE) -> float:
    """Run-time omega from one row of bin logits, *sticking to the way it already turns*: of the modes
    (local maxima) whose mass (the bin and its neighbours) is at least ``keep`` times the largest, the one
    nearest ``previous`` (the omega chosen one step before; None: the largest), decoded as in
    :func:`decode_omega`.  Plain argmax flips between two equally likely turns from one frame to the next
    and the robot wiggles in place; remembering the choice (the behavior's memory, reset with it) turns
    it all the way round until the door makes the other way unlikely."""
    z = np.asarray(logits, np.float64).reshape(-1)
    p = np.exp(z - z.max())
    p /= p.sum()
    pad = np.concatenate([[0.0], p, [0.0]])
    mass = pad[:-2] + pad[1:-1] + pad[2:]
    modes = [k for k in range(len(p)) if pad[k + 1] >= pad[k] and pad[k + 1] >= pad[k + 2]]
    top = max(modes, key=lambda k: mass[k])
    k = top
    if previous is not None:
        ok = [m for m in modes if mass[m] >= keep * mass[top]]
        k = min(ok, key=lambda m: (abs(float(centres[m]) - previous), -mass[m]))
    lo, hi = max(k - 1, 0), min(k + 2, len(p))
    return float((p[lo:hi] * centres[lo:hi]).sum() / max(p[lo:hi].sum(), 1e-12))


def two_hot(omega: torch.Tensor, centres: torch.Tensor) -> torch.Tensor:
    """(B,) scaled omega in [-1, 1] -> (B, bins) soft label on the two nearest centres whose mean is omega."""
    bins = len(centres)
    pos = (omega.clamp(-1.0, 1.0) + 1.0) / 2.0 * (bins - 1)
    lo = pos.floor().clamp(0, bins - 2)
    frac = (pos - lo).unsqueeze(1)
    lo = lo.long().unsqueeze(1)
    t = torch.zeros(len(omega), bins, dtype=omega.dtype, device=omega.device)
    t.scatter_(1, lo, 1.0 - frac)
    t.scatter_add_(1, lo + 1, frac)
    return t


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
