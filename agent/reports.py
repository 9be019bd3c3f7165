"""Writing the ``--json PATH`` reports of ``behavenav eval ...`` and ``behavenav explore``: one rule for
creating the folder and for the one-line error when the path cannot be written."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from agent.errors import BehavenavError


def write_json_report(path: str | Path, report: Any, *, default=None) -> Path:
    """Write ``report`` as indented JSON to ``path`` (folders created); BehavenavError naming the path."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(report, indent=1, default=default) + "\n")
    except OSError as exc:
        raise BehavenavError(f"cannot write --json {path}: {exc.strerror or exc}") from None
    return path
