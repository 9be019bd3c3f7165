"""Writing a picture as a PNG file: the one place that turns a failed write into a clear error."""
from __future__ import annotations

from pathlib import Path

from agent.errors import BehavenavError


def save_png(image, path: str | Path, what: str = "") -> Path:
    """Save a PIL ``image`` as PNG at ``path`` (making its folder); returns the path.  A failed write is
    a :class:`BehavenavError` naming the file (``what`` says what it is: "map picture", ...)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        image.save(path, format="PNG")
    except (OSError, ValueError) as exc:
        raise BehavenavError(f"cannot write {what + ' ' if what else ''}{path}: "
                             f"{getattr(exc, 'strerror', None) or exc}") from None
    return path
