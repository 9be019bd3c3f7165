"""The route IR: what a direction *means*, before it is grounded on a graph.

Plain frozen dataclasses so tests can compare them and ``--explain`` can print them.  A route is an
ordered tuple of steps; each step keeps the words it came from (``text``) so that grounding errors can
quote the phrase a person wrote.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Literal, Optional, Union

Side = Literal["left", "right", "straight", "across"]
Where = Literal["end", "junction", "hall"]

#: ordinal value meaning "the last one"
LAST = -1


class Next(int):
    """The ordinal of "the next door": 1, counted from wherever the words last placed you - which
    may be a landmark the graph does not know ("after the sofa, the next door on the left")."""

    def __repr__(self) -> str:
        return "Next(1)"


NEXT = Next(1)


@dataclass(frozen=True)
class PlaceRef:
    """A place as a person names it: ``office 3`` -> kind office, number 3; ``the kitchen`` -> kind only."""

    kind: Optional[str]  # office, room, kitchen, bathroom, meeting room, hall, or None (a bare id)
    number: Optional[str] = None
    ident: Optional[str] = None  # an id typed as is ("O-3")

    def __str__(self) -> str:
        if self.ident:
            return self.ident
        return f"{self.kind} {self.number}" if self.number is not None else f"the {self.kind}"


@dataclass(frozen=True)
class Exit:
    """Leave the current place: ``exit the office to the left``, ``go out``."""

    side: Optional[Side] = None
    place: Optional[PlaceRef] = None
    text: str = ""


@dataclass(frozen=True)
class Turn:
    """Turn at a decision point: ``at the end of the hall take a right``, ``take the second left``;
    ``side=None``: whichever way the corridor goes (``go around the corner``)."""

    side: Optional[Side]
    at: Optional[Where] = None
    ordinal: Optional[int] = None
    immediate: bool = False
    hall: Optional[PlaceRef] = None
    text: str = ""
    again: bool = False  # "turn right again", "another right": a new turn, not the last one restated


@dataclass(frozen=True)
class Follow:
    """Go along: ``follow the corridor until the end``, ``go straight through the intersection``,
    ``walk down the hallway past two doors``, ``cross hall 1``."""

    until: Optional[Where] = None
    through: Optional[Where] = None
    doors: Optional[int] = None
    hall: Optional[PlaceRef] = None
    text: str = ""
    landmark: bool = False  # "until you pass the window": a bound the graph cannot see


@dataclass(frozen=True)
class Enter:
    """Go into a place: ``enter the second door on your left``, ``the kitchen is the third room on the
    right``, ``go into the room directly across``, ``enter office 5``."""

    side: Optional[Side] = None
    ordinal: Optional[int] = None
    place: Optional[PlaceRef] = None
    text: str = ""
    #: placed by a landmark ("the door on the left after the sofa", "just before the fridge") rather
    #: than counted: the graph does not know landmarks, so the door is somewhere along the way
    landmark: bool = False
    #: "the door to the right of the bed": on the wall ahead beside a landmark, i.e. round the corner
    #: to ``side`` and at once on the other hand (or, with no corner there, just a door on ``side``)
    beside: bool = False


@dataclass(frozen=True)
class Goal:
    """A destination by name only: ``go to office 8``, ``to the kitchen``."""

    place: PlaceRef
    text: str = ""


Step = Union[Exit, Turn, Follow, Enter, Goal]


@dataclass(frozen=True)
class Route:
    """The meaning of one instruction: steps in the order they are to be done."""

    steps: tuple[Step, ...] = field(default_factory=tuple)
    text: str = ""

    def destination(self) -> Optional[PlaceRef]:
        """The last place the route goes into (named in an Enter or Goal), if any."""
        for step in reversed(self.steps):
            if isinstance(step, (Enter, Goal)) and step.place is not None:
                return step.place
        return None


def step_to_dict(step: Step) -> dict:
    """JSON-friendly form of a step (for ``--explain``)."""
    data = {"step": type(step).__name__.lower()}
    for key, value in asdict(step).items():
        if value is None or value is False or key == "text":
            continue
        data[key] = value
    data["text"] = step.text
    return data


def route_to_dict(route: Route) -> list[dict]:
    return [step_to_dict(s) for s in route.steps]
