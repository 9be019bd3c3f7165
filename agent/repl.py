"""The interactive agent: type directions in English, watch the robot follow them.

:class:`Session` does one turn per line (a direction or a ``:command``) and writes what happens through
``say``; it knows nothing of terminals, so the REPL, transcripts (:mod:`agent.transcript`) and tests
drive the same code.  :func:`run_repl` is the prompt_toolkit loop around it: history, completion of place
names and commands, and Ctrl-C, which stops a running mission (the SIGINT handler sets the executor's
``should_stop`` flag) without leaving the REPL.
"""
from __future__ import annotations

import importlib
import importlib.util
import shlex
import signal
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from agent.api import Building, DirectionError, Mission, Robot
from agent.errors import BehavenavError
from agent.graph import Triplet, format_triplet
from agent.progress import ActivationEvent

#: meta-command -> (arguments, what it does); the order is the order of :help
COMMANDS: dict[str, tuple[str, str]] = {
    ":help": ("", "this list"),
    ":where": ("", "where the robot believes it is, and where it really is"),
    ":map": ("[PNG]", "top-down map with the trajectory so far (default behavenav-map.png)"),
    ":view": ("[PNG]", "the robot's camera frame now (default behavenav-view.png)"),
    ":plan": ("A B", "the plan with the fewest activations from A to B (the robot does not move)"),
    ":go": ("PLACE", "go to a place id, e.g. :go O8"),
    ":explore": ("[N]", "explore the building with behaviors and perception, at most N activations"),
    ":reset": ("", "put the robot back in its start office and forget the trajectory"),
    ":seed": ("N", "a new building with seed N (same size), robot in O1"),
    ":save": ("FILE", "write this session as a replayable transcript (behavenav replay FILE)"),
    ":quit": ("", "leave (Ctrl-D too)"),
}

EXAMPLE = "leave the office and turn left. office 4 is the second door on the right"
#: words of directions, completed like place names
WORDS = ("leave", "office", "turn", "left", "right", "straight", "corridor", "hallway", "follow", "cross",
         "hall", "exit", "enter", "door", "first", "second", "third", "fourth", "last", "intersection",
         "junction", "through", "until", "end", "directly", "across", "room", "take", "the")


@dataclass
class Turn:
    """What one line did, as transcripts record and check it."""
    line: str
    plan: list[Triplet] | None = None     # the plan shown (directions, :go, :plan)
    mission: Mission | None = None        # the mission run, if any
    error: str | None = None              # the line was rejected: nothing moved
    output: list[str] = field(default_factory=list)
    after: tuple[str | None, str | None] | None = None   # (believed, true) place after the line

    @property
    def text(self) -> str:
        return "\n".join(self.output)


def _step_words(step: dict) -> str:
    """A parsed step (:func:`grammar.ir.step_to_dict`) in a few words: ``enter(left, office 9, #1)``."""
    d = dict(step)
    name = d.pop("step")
    d.pop("text", None)
    ordinal = d.pop("ordinal", None)
    parts = [str(d.pop("side"))] if "side" in d else []
    for key in ("until", "through", "at"):
        if key in d:
            parts.append(f"{key} {d.pop(key)}")
    for key in ("place", "hall"):
        if key in d:
            ref = d.pop(key)
            parts.append(f"{ref['kind'] or ''} {ref['number'] or ref['ident'] or ''}".strip() or "place")
    if ordinal is not None:
        parts.append("last" if ordinal == -1 else f"#{ordinal}")
    parts += [k if v is True else f"{k} {v}" for k, v in d.items()]
    return f"{name}({', '.join(parts)})"


class Session:
    """A building, a robot, and the turns typed so far."""

    def __init__(self, *, seed: int = 0, offices: int = 16, graph: str | None = None, start: str = "O1",
                 executor: str = "auto", gui: bool = False, out_dir: str | Path = ".",
                 say: Callable[[str], None] = print, write: Callable[[str], None] | None = None):
        self.seed, self.offices, self.graph_file, self.start = seed, offices, graph, start
        self.executor_name, self.gui, self.out_dir = executor, gui, Path(out_dir)
        self.say = self._say = say
        self.write = write or self._buffered     # partial lines for live progress
        self._partial = ""
        self.first_seed, self.first_start, self.first_graph = seed, start, graph   # for :save
        self.turns: list[Turn] = []
        self.stop = threading.Event()
        self.stop_after: int | None = None       # transcripts: "press Ctrl-C" after this many activations
        self.done = False
        self.robot: Robot | None = None
        self._load()

    def _buffered(self, text: str) -> None:
        """Without a terminal, partial lines are said once complete."""
        self._partial += text
        while "\n" in self._partial:
            line, self._partial = self._partial.split("\n", 1)
            self._say(line)

    # ---------------------------------------------------------------- building
    def _load(self) -> None:
        if self.robot is not None:
            self.robot.close()
        building = Building.load(self.graph_file, self.seed, self.offices) if self.graph_file else \
            Building.generate(self.seed, self.offices)
        self.robot = Robot(building, self.start, executor=self.executor_name, gui=self.gui, seed=self.seed)
        if building.seed is not None:
            self.seed = building.seed

    def banner(self) -> str:
        r = self.robot
        how = {"vision": "driven by the vision executor (camera images only)",
               "expert": "driven by the expert (ground truth, not vision)",
               "none": "on a map only: plans are shown, not driven"}[r.executor]
        return (f"building  {r.building.describe()}\nrobot     in {r.start}, {how}\n"
                f"type directions in English, e.g. \"{EXAMPLE}\"; :help lists commands, Ctrl-C stops a mission")

    def places(self) -> list[str]:
        """Place ids and names, and the words of directions, for completion."""
        words = set(WORDS)
        for node, attrs in self.robot.graph.nodes(data=True):
            words.add(str(node))
            if attrs.get("kind") not in ("point", "junction") and attrs.get("name"):
                words.add(str(attrs["name"]))
            if attrs.get("label"):
                words.add(str(attrs["label"]))
        return sorted(words)

    # ---------------------------------------------------------------- one line
    def handle(self, line: str) -> Turn | None:
        """Do one line; returns its :class:`Turn` (None for a blank line)."""
        line = line.strip()
        if not line:
            return None
        turn = Turn(line)
        say, write, partial = self.say, self.write, [""]

        def tee(text: str) -> None:
            turn.output.append(text)
            say(text)

        def tee_write(text: str) -> None:
            write(text)
            *lines, partial[0] = (partial[0] + text).split("\n")
            turn.output.extend(lines)
        self.say, self.write = tee, tee_write
        try:
            if line.startswith(":"):
                self._meta(turn, line)
            else:
                self._direction(turn, line)
        except DirectionError as exc:
            turn.error = str(exc)
            tee(f"cannot follow that: {exc}")
            tee("the robot did not move")
        except BehavenavError as exc:
            turn.error = str(exc)
            tee(f"error: {exc}")
        except Exception as exc:      # a bug should not end the session; say what it was in one line
            turn.error = f"{type(exc).__name__}: {exc}"
            tee(f"internal error (please report it): {turn.error}")
        finally:
            self.say, self.write = say, write
        turn.after = self.robot.where()
        self.turns.append(turn)
        return turn

    def _direction(self, turn: Turn, text: str) -> None:
        found = self.robot.translate(text)
        self.say("parse     " + "  ".join(_step_words(s) for s in found.get("ir") or []))
        plan = [tuple(t) for t in found["plan"]]
        for note in found.get("notes") or []:
            self.say(f"note      {note}")
        self._run(turn, plan, lambda: self.robot.run(plan, direction=text, on_event=self._progress,
                                                     should_stop=self.stop.is_set), found["goal"])

    def _show_plan(self, plan: list[Triplet], goal: str) -> None:
        from agent.planner import activations
        self.say(f"plan      {len(plan)} triplets, {activations(plan)} activations, goal {goal}")
        for t in plan:
            self.say(f"            {format_triplet(t)}")

    def _run(self, turn: Turn, plan: list[Triplet], go: Callable[[], Mission], goal: str) -> None:
        turn.plan = plan
        self._show_plan(plan, goal)
        if self.robot.executor == "none":
            self.say("outcome   not run: this building is a graph only (give a seed to drive in it)")
            return
        self.say(f"run       {self.robot.executor} executor   (Ctrl-C stops)")
        self.stop.clear()
        if self.stop_after == 0:
            self.stop.set()
        self._live, self._ended = LiveProgress(self.write), 0
        with _stop_on_sigint(self.stop, self._live.interrupt):
            try:
                mission = go()
            finally:
                self._live.close()
        turn.mission = mission
        self._outcome(mission)

    def _progress(self, e: ActivationEvent) -> None:
        if e.kind == "end":
            self._ended += 1
            if self.stop_after is not None and self._ended >= self.stop_after:
                self.stop.set()
        self._live(e)

    def _outcome(self, m: Mission) -> None:
        r = m.result
        self.say(f"believes  {r.believed_place or 'lost'}   really at {r.true_place}   "
                 f"({r.steps} steps{f', {r.replans} replans' if r.replans else ''})")
        self.say(f"outcome   {'SUCCESS' if m.reached else 'FAILURE'}: {m.why}")

    # ---------------------------------------------------------------- meta-commands
    def _meta(self, turn: Turn, line: str) -> None:
        try:
            words = shlex.split(line)
        except ValueError as exc:
            raise BehavenavError(f"cannot read {line!r}: {exc}") from None
        cmd, args = words[0].lower(), words[1:]
        if cmd not in COMMANDS:
            close = [c for c in COMMANDS if c.startswith(cmd[:3])] or list(COMMANDS)
            raise BehavenavError(f"unknown command {cmd}; commands: {' '.join(close)} (:help explains them)")
        want = COMMANDS[cmd][0]
        if (want in ("", "[PNG]", "[N]") and len(args) > (1 if want else 0)) or \
                (want in ("PLACE", "N", "FILE") and len(args) != 1) or (want == "A B" and len(args) != 2):
            raise BehavenavError(f"usage: {cmd} {want}".rstrip())
        getattr(self, "_cmd_" + cmd[1:])(turn, *args)

    def _cmd_help(self, turn: Turn) -> None:
        self.say("type a direction in English, e.g.:")
        self.say(f"  {EXAMPLE}")
        self.say("  go to the kitchen      take the second door on the left      cross the hall")
        for cmd, (args, what) in COMMANDS.items():
            self.say(f"  {(cmd + ' ' + args).strip():<12} {what}")

    def _cmd_where(self, turn: Turn) -> None:
        believed, true = self.robot.where()
        pose = self.robot.pose
        self.say(f"believes  {believed or 'lost (it does not know where it is)'}")
        if true is not None:
            self.say(f"really    {true}  (x {pose[0]:.1f} m, y {pose[1]:.1f} m, heading {pose[2] * 57.2958 + 0.0:.0f} deg)")

    def _png(self, name: str | None, default: str) -> Path:
        path = Path(name or default)
        return path if path.is_absolute() else self.out_dir / path

    def _cmd_map(self, turn: Turn, name: str | None = None) -> None:
        path = self.robot.save_map(self._png(name, "behavenav-map.png"),
                                   title=f"seed {self.seed}: {len(self.robot.missions)} missions")
        self.say(f"map       {path}  ({len(self.robot.trajectory)} trajectory points)")

    def _cmd_view(self, turn: Turn, name: str | None = None) -> None:
        self.say(f"view      {self.robot.save_view(self._png(name, 'behavenav-view.png'))}")

    def _cmd_plan(self, turn: Turn, a: str, b: str) -> None:
        from agent.planner import plan_route
        from grammar.describe import describe
        try:
            plan = plan_route(self.robot.graph, a, b)
        except BehavenavError as exc:
            raise DirectionError(str(exc)) from None
        turn.plan = plan
        self._show_plan(plan, b)
        if plan:
            self.say(f"in words  \"{describe(plan, self.robot.graph)}\"")

    def _cmd_go(self, turn: Turn, place: str) -> None:
        plan = self.robot.plan_to(place)
        if not plan:
            raise DirectionError(f"the robot is already at {place}: nothing to do")
        self._run(turn, plan, lambda: self.robot.run(plan, direction=f":go {place}", on_event=self._progress,
                                                     should_stop=self.stop.is_set), place)

    def _cmd_explore(self, turn: Turn, budget: str | None = None) -> None:
        if budget is not None and not budget.isdigit():
            raise BehavenavError(f"usage: :explore [N], with N a number of activations, got {budget!r}")
        if importlib.util.find_spec("agent.explore") is None or \
                not hasattr(importlib.import_module("agent.explore"), "Explorer"):
            self.say("explore   not available yet: exploration (agent.explore) is not part of this install")
            return
        from agent.explore import Explorer
        from agent.graph import save_graph
        from sim.body import SimBody
        world = self.robot.world()
        world.reset_robot(*self.robot.pose)
        body = SimBody(world)
        self.stop.clear()
        self.say("explore   the robot builds its own graph from camera images (Ctrl-C stops)")
        try:
            with _stop_on_sigint(self.stop):
                found = Explorer(body, should_stop=self.stop.is_set, on_event=self._explore_event,
                                 **({"max_activations": int(budget)} if budget else {})).run()
        finally:                      # the robot moved, whatever happened
            self.robot.pose = tuple(world.pose())
            self.robot.trajectory += body.true_trajectory()[1:]
            self.robot.place = None   # its places now have the explorer's names, not the map's
        path = self.out_dir / "explored-graph.json"
        save_graph(found.graph, path)
        self.say(f"explored  {found.graph.number_of_nodes()} places, {found.graph.number_of_edges()} triplets, "
                 f"{found.activations} activations, {found.steps} steps, stopped by {found.stopped_by}; "
                 f"graph written to {path}")
        self.say("          the robot's map is unchanged; it does not know where it is on it: :reset")

    def _explore_event(self, e) -> None:
        if e.kind == "activation" and e.triplet:
            self.say(f"  {e.behavior:<4} {format_triplet(e.triplet)}  {'ok' if e.ok else 'failed'}")

    def _cmd_reset(self, turn: Turn) -> None:
        self.robot.reset()
        self.say(f"reset     the robot is back in {self.robot.start}")

    def _cmd_seed(self, turn: Turn, n: str) -> None:
        try:
            seed = int(n)
        except ValueError:
            raise BehavenavError(f"usage: :seed N, with N a whole number, got {n!r}") from None
        self.seed, self.graph_file, self.start = seed, None, "O1"
        self._load()
        self.say(f"building  {self.robot.building.describe()}\nrobot     in {self.robot.start}")

    def _cmd_save(self, turn: Turn, name: str) -> None:
        from agent.transcript import session_text
        path = Path(name)
        try:
            path.write_text(session_text(self), encoding="utf-8")
        except OSError as exc:
            raise BehavenavError(f"cannot write transcript {path}: {exc.strerror or exc}") from None
        self.say(f"saved     {path} ({len(self.turns)} turns; behavenav replay {path})")

    def _cmd_quit(self, turn: Turn) -> None:
        self.done = True

    def close(self) -> None:
        if self.robot is not None:
            self.robot.close()


class LiveProgress:
    """Prints a mission's activations as they happen: a line opened when an activation starts and
    closed when it ends (re-localisations and re-plans get lines of their own).  ``write`` takes text
    with its own newlines, so a terminal shows the half-done line while the behavior runs."""

    def __init__(self, write: Callable[[str], None], indent: str = "  "):
        self.write, self.indent, self.open = write, indent, False

    def __call__(self, e: ActivationEvent) -> None:
        if e.kind == "start":
            self.close()
            span = f"{e.triplets[0][0]} -> {e.triplets[-1][2]}" if e.triplets else ""
            self.write(f"{self.indent}{e.behavior:<4} {span:<20} ")
            self.open = True
            return
        if e.kind == "end":
            tail = f"{e.steps:4d} steps  {'ok' if e.ok else 'FAILED'}  ({e.ended_by})"
            self.write(tail + "\n" if self.open else f"{self.indent}{e.behavior:<4} {tail}\n")
            self.open = False
            return
        self.close()
        self.write(f"{self.indent}{e.kind:<11} {e.place or ''} {e.detail}".rstrip() + "\n")

    def close(self) -> None:
        if self.open:
            self.write("\n")
            self.open = False

    def interrupt(self) -> None:
        """Ctrl-C: the terminal echoed ``^C`` on the current line; what follows starts a new one."""
        if self.open:
            self.close()
        else:
            self.write("\n")


@contextmanager
def _stop_on_sigint(flag: threading.Event, on_signal: Callable[[], None] | None = None):
    """While a mission runs, Ctrl-C sets ``flag`` (polled by the executor) instead of raising;
    ``on_signal`` runs too (the REPL ends the line the terminal echoed ``^C`` on)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(*_) -> None:
        if not flag.is_set() and on_signal:
            on_signal()
        flag.set()
    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


# ------------------------------------------------------------------------------------------------
# the prompt_toolkit loop
# ------------------------------------------------------------------------------------------------

def _completer(session: Session):
    from prompt_toolkit.completion import Completer, Completion

    class PlaceCompleter(Completer):
        """Commands after a colon, place ids and names elsewhere."""

        def get_completions(self, document, complete_event):
            before = document.text_before_cursor
            word = document.get_word_before_cursor(WORD=True)
            if before.lstrip().startswith(":") and " " not in before.lstrip():
                for cmd in COMMANDS:
                    if cmd.startswith(word.lower()):
                        yield Completion(cmd, -len(word), display_meta=COMMANDS[cmd][1])
                return
            if not word:
                return
            for place in session.places():
                if place.lower().startswith(word.lower()):
                    yield Completion(place, -len(word))
    return PlaceCompleter()


def run_repl(session: Session, *, input=None, output=None, history_file: str | None = None) -> int:
    """Prompt, handle, repeat until :quit or Ctrl-D.  ``input``/``output``: prompt_toolkit's (tests pass a
    pipe input and a DummyOutput)."""
    from prompt_toolkit import PromptSession
    from prompt_toolkit.history import FileHistory, InMemoryHistory
    history = InMemoryHistory()
    if history_file:
        try:
            Path(history_file).touch()
            history = FileHistory(history_file)
        except OSError:
            pass
    prompt = PromptSession(history=history, completer=_completer(session), complete_while_typing=False,
                           input=input, output=output)
    session.say(session.banner())
    while not session.done:
        try:
            line = prompt.prompt("behavenav> ")
        except KeyboardInterrupt:       # Ctrl-C at the prompt: a fresh line, as in Python's REPL
            continue
        except EOFError:                # Ctrl-D
            break
        try:
            session.handle(line)
        except KeyboardInterrupt:       # Ctrl-C outside a mission (parsing, drawing): the line is dropped
            session.say("interrupted")
    return 0
