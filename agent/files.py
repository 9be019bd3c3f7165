"""Reading the project's text files (graphs, transcripts, tours) with one rule for what a user sees
when the file is missing, a folder or unreadable: one line naming the file, never a traceback."""
from __future__ import annotations

from pathlib import Path

from agent.errors import BehavenavError


def read_text_file(path: str | Path, what: str, expected: str) -> str:
    """The UTF-8 text of ``path``; BehavenavError calling it ``what`` (e.g. "graph file") otherwise,
    saying ``expected`` (e.g. "a .json or triplet text file") when a folder was given."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise BehavenavError(f"{what} {path} does not exist") from None
    except IsADirectoryError:
        raise BehavenavError(f"{what} {path} is a directory, expected {expected}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BehavenavError(f"cannot read {what} {path}: {exc}") from None
