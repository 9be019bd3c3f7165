"""Every shipped transcript replays as written (``behavenav replay transcripts/*.txt``): the REPL, the
grammar, the planner and the executor each transcript names still do what the transcript says."""
from pathlib import Path

import pytest

from agent.transcript import load_transcript, replay

TRANSCRIPTS = sorted((Path(__file__).parent.parent / "transcripts").glob("*.txt"))


def test_there_are_transcripts_showing_the_features():
    assert len(TRANSCRIPTS) >= 8
    text = "\n".join(p.read_text() for p in TRANSCRIPTS)
    for feature in ("error:", "stop-after:", "> :go", "> :plan", "ccr", "chl", "second door", "oio"):
        assert feature in text, feature


@pytest.mark.parametrize("path", TRANSCRIPTS, ids=lambda p: p.stem)
def test_transcript_replays(path, tmp_path):
    import torch
    torch.set_num_threads(1)
    lines: list[str] = []
    result = replay(load_transcript(path), out_dir=tmp_path, report=lines.append)
    assert result.failed == 0, "\n".join(lines)
    assert result.passed > 0
