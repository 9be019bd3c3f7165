"""Transcripts: a REPL session written down, with the outcome each line is expected to have.

The format is plain text, one item per line; ``#`` starts a comment, blank lines are ignored::

    building: seed 0, offices 16      # required, first: the building (sim.floorplan.generate)
    start: O1                         # optional: the office the robot starts in (default O1)
    executor: expert                  # optional: vision or expert (default: vision where installed)

    > leave the office and turn left. office 4 is the second door on the right
    plan: <O1 | ool | EO1r> <EO1r | cf | EO2r>          # the plan, in the paper's notation;
    plan: <EO2r | cf | EO4r> <EO4r | ior | O4>          #   several plan: lines join up
    reached: O4

A line starting with ``>`` is typed into the REPL: a direction or a meta-command (``:go O8``, ``:plan A B``,
``:reset``, ``:seed N``, ``:where`` ...).  The lines after it say what must happen:

==================  ===========================================================================
``plan: <..> ...``  the plan shown is exactly these triplets
``goal: O4``        the plan ends at O4
``reached: O4``     the mission ran and the robot really is in O4, where the plan leads
``failed: TEXT``    the mission ran and did not get there; the reason contains TEXT (may be empty)
``at: EO4r``        after the line, the robot really is at this place
``believes: O4``    after the line, the robot believes it is here
``error: TEXT``     the line is rejected (the robot does not move); the message contains TEXT
``says: TEXT``      the output of the line contains TEXT
``stop-after: N``   press Ctrl-C once N activations have ended (how an interrupted mission is replayed)
==================  ===========================================================================

A mission with neither ``reached:`` nor ``failed:`` must reach its goal; a line without ``error:`` must not
be rejected.  :func:`session_text` writes a session in this format (``:save FILE`` in the REPL).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from agent.errors import BehavenavError
from agent.graph import Triplet, format_triplet

EXPECTATIONS = ("plan", "goal", "reached", "failed", "at", "believes", "error", "says", "stop-after")
HEADERS = ("building", "start", "executor", "graph")
_TRIPLET = re.compile(r"<\s*([^|<>\s]+)\s*\|\s*([a-z]+)\s*\|\s*([^|<>\s]+)\s*>")
_BUILDING = re.compile(r"^seed\s+(-?\d+)\s*(?:,\s*|\s+)offices\s+(\d+)$")


@dataclass
class Step:
    """One typed line and what it must do."""
    line: str
    lineno: int
    expect: dict[str, str] = field(default_factory=dict)
    plan: list[Triplet] | None = None


@dataclass
class Transcript:
    source: str
    seed: int = 0
    offices: int = 16
    start: str = "O1"
    executor: str = "auto"
    graph: str | None = None
    steps: list[Step] = field(default_factory=list)


def _fail(source: str, lineno: int, what: str) -> BehavenavError:
    return BehavenavError(f"{source}:{lineno}: {what}")


def parse_transcript(text: str, source: str = "<transcript>") -> Transcript:
    """Read the format above; a mistake names ``file:line`` and what is accepted there."""
    t = Transcript(source)
    seen_building = False
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith(">"):
            if not seen_building:
                raise _fail(source, lineno, "the transcript must start with 'building: seed N, offices K'")
            typed = line[1:].strip()
            if not typed:
                raise _fail(source, lineno, "'>' must be followed by a direction or a :command")
            t.steps.append(Step(typed, lineno))
            continue
        key, sep, value = line.partition(":")
        key, value = key.strip().lower(), value.strip()
        if not sep or key not in HEADERS + EXPECTATIONS:
            raise _fail(source, lineno, f"cannot read {raw.strip()!r}; expected '> typed line', a header "
                        f"({', '.join(h + ':' for h in HEADERS)}) or an expectation "
                        f"({', '.join(e + ':' for e in EXPECTATIONS)})")
        if key in HEADERS:
            if t.steps:
                raise _fail(source, lineno, f"'{key}:' is a header: it must come before the first '>' line")
            _header(t, key, value, lineno)
            seen_building |= key == "building"
            continue
        if not t.steps:
            raise _fail(source, lineno, f"'{key}:' says what a typed line must do: put it after a '> ...' line")
        step = t.steps[-1]
        if key == "plan":
            found = _TRIPLET.findall(value)
            if not found or _TRIPLET.sub("", value).strip():
                raise _fail(source, lineno, f"plan: takes triplets in the paper's notation, e.g. "
                            f"'plan: <O1 | ool | EO1r> <EO1r | cf | EO2r>', got {value!r}")
            step.plan = (step.plan or []) + [tuple(x) for x in found]
        elif key == "stop-after":
            if not value.isdigit():
                raise _fail(source, lineno, f"stop-after: takes a number of activations (0 or more), got {value!r}")
            step.expect[key] = value
        elif key in step.expect:
            raise _fail(source, lineno, f"'{key}:' given twice for the line at {source}:{step.lineno}")
        elif key in ("goal", "reached", "at", "believes") and not re.fullmatch(r"\S+", value):
            raise _fail(source, lineno, f"'{key}:' takes one place id (e.g. O4, EO3r, H1s), got {value!r}")
        else:
            step.expect[key] = value
    if not seen_building:
        raise _fail(source, 1, "no 'building: seed N, offices K' line: a transcript must say which building")
    return t


def _header(t: Transcript, key: str, value: str, lineno: int) -> None:
    if key == "building":
        m = _BUILDING.match(value)
        if not m:
            raise _fail(t.source, lineno, f"building: takes 'seed N, offices K' (e.g. 'building: seed 0, "
                        f"offices 16'), got {value!r}")
        t.seed, t.offices = int(m.group(1)), int(m.group(2))
    elif key == "start":
        t.start = value
    elif key == "executor":
        if value not in ("vision", "expert", "auto"):
            raise _fail(t.source, lineno, f"executor: takes vision, expert or auto, got {value!r}")
        t.executor = value
    else:
        t.graph = value


def load_transcript(path: str | Path) -> Transcript:
    from agent.files import read_text_file
    return parse_transcript(read_text_file(path, "transcript", "a transcript text file"), str(path))


# ------------------------------------------------------------------------------------------------
# checking a turn
# ------------------------------------------------------------------------------------------------

def check_turn(step: Step, turn, where: tuple[str | None, str | None]) -> list[str]:
    """What about ``turn`` (an :class:`agent.repl.Turn`) differs from ``step``'s expectations."""
    e, bad = step.expect, []
    m = turn.mission
    if turn.error is not None and "error" not in e:
        bad.append(f"unexpected error: {turn.error}")
    if "error" in e:
        if turn.error is None:
            bad.append(f"expected an error containing {e['error']!r}, but the line was accepted")
        elif e["error"].lower() not in turn.error.lower():
            bad.append(f"expected an error containing {e['error']!r}, got: {turn.error}")
    if step.plan is not None and [tuple(x) for x in turn.plan or []] != step.plan:
        got = " ".join(format_triplet(x) for x in turn.plan or []) or "no plan"
        bad.append(f"expected plan {' '.join(format_triplet(x) for x in step.plan)}, got {got}")
    if "goal" in e and (not turn.plan or turn.plan[-1][2] != e["goal"]):
        bad.append(f"expected goal {e['goal']}, got {turn.plan[-1][2] if turn.plan else 'no plan'}")
    if m is not None and "failed" not in e and "stop-after" not in e and not m.reached:
        bad.append(f"expected to reach {e.get('reached', m.goal)}: {m.why}")
    if "reached" in e:
        if m is None:
            bad.append(f"expected a mission reaching {e['reached']}, but none ran")
        elif m.reached and m.true_place != e["reached"]:
            bad.append(f"expected to reach {e['reached']}, reached {m.true_place}")
    if "failed" in e:
        if m is None:
            bad.append("expected a mission that fails, but none ran")
        elif m.reached:
            bad.append(f"expected the mission to fail ({e['failed']!r}), but it {m.why}")
        elif e["failed"].lower() not in m.why.lower():
            bad.append(f"expected the failure to say {e['failed']!r}, got: {m.why}")
    if "believes" in e and where[0] != e["believes"]:
        bad.append(f"expected the robot to believe it is at {e['believes']}, it believes {where[0] or 'nothing'}")
    if "at" in e and where[1] != e["at"]:
        bad.append(f"expected the robot to be at {e['at']}, it is at {where[1]}")
    if "says" in e and e["says"].lower() not in turn.text.lower():
        bad.append(f"expected the output to contain {e['says']!r}")
    return bad


@dataclass
class ReplayResult:
    source: str
    passed: int = 0
    failed: int = 0


def replay(t: Transcript, *, out_dir: str | Path, executor: str | None = None,
           report: Callable[[str], None] = print, verbose: Callable[[str], None] | None = None) -> ReplayResult:
    """Replay ``t`` headless; ``report`` gets one pass/fail line per turn (``verbose`` the REPL's output)."""
    from agent.repl import Session
    session = Session(seed=t.seed, offices=t.offices, graph=t.graph, start=t.start,
                      executor=executor or t.executor, out_dir=out_dir, say=verbose or (lambda _: None))
    result = ReplayResult(t.source)
    try:
        for step in t.steps:
            session.stop_after = int(step.expect["stop-after"]) if "stop-after" in step.expect else None
            turn = session.handle(step.line)
            bad = check_turn(step, turn, session.robot.where())
            shown = step.line if len(step.line) <= 60 else step.line[:57] + "..."
            if bad:
                result.failed += 1
                report(f"FAIL {t.source}:{step.lineno}  > {shown}")
                for b in bad:
                    report(f"       {b}")
            else:
                result.passed += 1
                report(f"pass {t.source}:{step.lineno}  > {shown}  ({_summary(turn)})")
            if session.done:
                break
    finally:
        session.close()
    return result


def _summary(turn) -> str:
    if turn.error is not None:
        return "rejected as expected"
    if turn.mission is not None:
        m = turn.mission
        return m.why if m.reached or m.result.interrupted else f"failed as expected: {m.why}"
    if turn.plan is not None:
        return f"plan of {len(turn.plan)} triplets"
    return "ok"


# ------------------------------------------------------------------------------------------------
# writing a session
# ------------------------------------------------------------------------------------------------

def session_text(session) -> str:
    """The session's turns so far as a transcript whose replay expects what happened."""
    executor = session.robot.executor if session.robot.executor in ("vision", "expert") else "auto"
    lines = ["# behavenav transcript, written by :save in the REPL", f"building: seed {session.first_seed}, "
             f"offices {session.offices}", f"start: {session.first_start}", f"executor: {executor}"]
    if session.first_graph:
        lines.append(f"graph: {session.first_graph}")
    for turn in session.turns:
        if turn.line.split()[0].lower() in (":save", ":quit", ":help"):
            continue
        lines += ["", f"> {turn.line}"]
        if turn.plan:
            lines.append("plan: " + " ".join(format_triplet(x) for x in turn.plan))
        if turn.error is not None:
            lines.append(f"error: {turn.error}")
        m = turn.mission
        if m is not None:
            if m.result.interrupted:
                lines.append(f"stop-after: {sum(1 for a in m.activations if a.ended_by != 'stopped')}")
            if m.reached:
                lines.append(f"reached: {m.true_place}")
            else:
                lines.append(f"failed: {m.why}")
        if turn.after is not None and turn.after[1] is not None and not (m is not None and m.reached):
            lines.append(f"at: {turn.after[1]}")
    return "\n".join(lines) + "\n"
