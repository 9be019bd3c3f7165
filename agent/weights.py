"""Weight files: one format for every model, and clear errors when a file is missing or wrong.

A weight file is ``torch.save({"format": FORMAT, "model": name, "arch": {...}, "state": state_dict,
"meta": {...}})``; it is always loaded with ``torch.load(..., weights_only=True)`` (no pickled code).
``arch`` holds what is needed to rebuild the network (plain numbers and strings), ``meta`` the training
facts (command, data, epochs, validation figures, normalisation statistics).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from agent.errors import BehavenavError

FORMAT = "behavenav-weights-1"
#: Shipped weights live here (package data), one file per model: ``<name>.pt``.
SHIPPED = Path(__file__).resolve().parent / "weights"


def save_weights(path: str | Path, model: str, arch: dict[str, Any], state: dict, meta: dict[str, Any]) -> Path:
    import torch
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        torch.save({"format": FORMAT, "model": model, "arch": arch,
                    "state": {k: v.detach().cpu().contiguous() for k, v in state.items()}, "meta": meta}, tmp)
        tmp.replace(path)
    except OSError as exc:
        raise BehavenavError(f"cannot write weight file {path}: {exc.strerror or exc}") from None
    return path


def shipped(model: str) -> Path:
    """Path of the committed weight file of ``model``."""
    return SHIPPED / f"{model}.pt"


def load_weights(path: str | Path, model: str | None) -> dict[str, Any]:
    """The checkpoint dict of ``model`` (None: of any model) from ``path``; BehavenavError naming the
    file on any problem."""
    import torch
    path = Path(path)
    if not path.is_file():
        hint = " (train it with `behavenav train`)" if path.parent == SHIPPED else ""
        raise BehavenavError(f"weight file {path} for model {model!r} does not exist{hint}")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, not a torch file, pickled objects refused, ...
        raise BehavenavError(f"weight file {path} is unreadable or truncated: {type(exc).__name__}: "
                             f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        raise BehavenavError(f"weight file {path} is not a behavenav weight file (format {FORMAT!r} expected)")
    if model is not None and ckpt.get("model") != model:
        raise BehavenavError(f"weight file {path} holds model {ckpt.get('model')!r}, not {model!r}")
    return ckpt


def load_state(net, ckpt: dict[str, Any], path: str | Path) -> None:
    """Load ``ckpt['state']`` into ``net``; an architecture mismatch is a clear error, not a traceback."""
    try:
        net.load_state_dict(ckpt["state"], strict=True)
    except (RuntimeError, KeyError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BehavenavError(f"weight file {path} does not fit model {ckpt.get('model')!r}: {first}") from None
