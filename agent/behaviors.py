"""Navigational behaviors at run time: learned nets that turn camera images into velocities.

    from agent.behaviors import load_behavior
    b = load_behavior("oor")            # agent/weights/oo.pt, subgoal "right"
    b.reset()                           # new run: forget the frame memory
    vx, vy, omega = b.act(world.camera_gray())

A :class:`Behavior` sees only the camera image (and what it remembers of the last ones); when to stop is
not its job (perception switches behaviors).  One weight file per family serves its behaviors, steered
by the subgoal one-hot of ``agent.vocabulary.SUBGOAL_OF``; nets of one family are shared between the
Behavior objects made from the same file (:func:`load_net` caches them).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agent.errors import BehavenavError
from agent.vocabulary import FAMILY_OF, SUBGOALS, SUBGOAL_OF, check_behavior
from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH

_CACHE: dict[tuple[str, int, int], tuple[Any, dict]] = {}


def weight_path(family: str, weights: str | Path | None = None) -> Path:
    """The weight file of ``family``: the shipped one, ``weights/<family>.pt`` for a folder, or ``weights``."""
    from agent.weights import shipped
    if weights is None:
        return shipped(family)
    w = Path(weights)
    return w / f"{family}.pt" if w.is_dir() or w.suffix != ".pt" else w


def load_net(family: str, weights: str | Path | None = None):
    """(inference net, checkpoint) of ``family``; BehavenavError naming the file when it is missing,
    truncated or does not fit."""
    from agent.models import NavNet
    from agent.weights import load_state, load_weights
    path = weight_path(family, weights)
    try:
        st = path.stat()
        key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    except OSError:
        key = None
    if key is not None and key in _CACHE:
        return _CACHE[key]
    ckpt = load_weights(path, family)
    try:
        net = NavNet.from_arch(ckpt.get("arch") or {})
    except (KeyError, TypeError, ValueError) as exc:
        raise BehavenavError(f"weight file {path} has an architecture this code cannot build: {exc}") from None
    load_state(net, ckpt, path)
    net = net.eval().fused()                 # BatchNorm folded into the convolutions: faster, same outputs
    if key is not None:
        _CACHE[key] = (net, ckpt)
    return net, ckpt


class Behavior:
    """One navigational behavior (e.g. ``oor``): :meth:`reset`, then :meth:`act` once per control period."""

    def __init__(self, name: str, net, ckpt: dict | None = None) -> None:
        import torch
        from agent.models import FrameStack
        self.name = check_behavior(name)
        self.family = FAMILY_OF[name]
        self.net = net
        self.meta = (ckpt or {}).get("meta", {})
        self.subgoal = torch.tensor([[1.0 if g == SUBGOAL_OF[name] else 0.0 for g in SUBGOALS]])
        self.memory = FrameStack(net.frames, net.stride)
        self._omega: float | None = None         # the way it turned last (nets with omega bins)

    def reset(self) -> None:
        """Forget the frames seen so far and the way it was turning (call at the start of every run)."""
        self.memory.reset()
        self._omega = None

    def act(self, gray: np.ndarray) -> tuple[float, float, float]:
        """Velocities (vx, vy, omega) (m/s, m/s, rad/s, robot frame) for the current gray image
        (IMAGE_HEIGHT x IMAGE_WIDTH uint8)."""
        import torch
        from agent.models import pool, to_command
        g = np.asarray(gray)
        if g.shape != (IMAGE_HEIGHT, IMAGE_WIDTH):
            raise BehavenavError(f"behavior {self.name} needs a {IMAGE_HEIGHT}x{IMAGE_WIDTH} gray image, "
                                 f"got shape {g.shape}")
        with torch.inference_mode():
            stack = self.memory.push(pool(torch.from_numpy(np.ascontiguousarray(g))))
            if not getattr(self.net, "omega_bins", 0):
                return to_command(self.net(stack.unsqueeze(0), self.subgoal)[0].numpy())
            out = self.net.branch(stack.unsqueeze(0), self.subgoal)[0].numpy()
        from agent.models import KEEP_MODE, KEEP_MODE_OF, choose_omega
        self._omega = choose_omega(out[2:], self.net.centres.numpy(), self._omega,
                                   KEEP_MODE_OF.get(self.family, KEEP_MODE))
        return to_command(np.array([out[0], out[1], self._omega]))


def load_behavior(name: str, weights: str | Path | None = None) -> Behavior:
    """The learned behavior ``name`` from the shipped weights of its family, or from ``weights`` (a
    folder holding ``<family>.pt``, or a .pt file)."""
    check_behavior(name)
    net, ckpt = load_net(FAMILY_OF[name], weights)
    return Behavior(name, net, ckpt)
