"""One instruction in, one result out: parse, check names, ground, decide.

Used by the CLI (``behavenav translate``) and the benchmark, so both judge the same thing.
"""
from __future__ import annotations

from typing import Optional, Union

import networkx as nx

from agent.errors import BehavenavError
from grammar.ground import GraphIndex, Grounding, ground, index
from grammar.ir import Enter, Exit, Follow, Goal, Route, Turn, route_to_dict
from grammar.parse import parse


def _check_names(route: Route, gi: GraphIndex) -> None:
    """Unknown destinations are an error before any walking: 'office 99' on a map without it."""
    for step in route.steps:
        place = getattr(step, "place", None)
        if place is None or isinstance(step, Exit) or place.kind == "hall":
            continue
        if not gi.places.matches(place):
            raise BehavenavError(f"unknown place {str(place)!r} in {step.text!r}; places on this map: "
                                 f"{gi.places.known()}")


def _why(step, node: str, gi: GraphIndex) -> str:
    """A short reason a phrase could not be followed at ``node``."""
    if isinstance(step, Exit):
        return f"{node} has no door that way" if gi.is_place(node) else "not in a room"
    if isinstance(step, Turn):
        return f"no {step.side or 'corner to turn'} turn ahead of {node}" if step.side else f"no corner ahead of {node}"
    if isinstance(step, Enter):
        what = f"{step.place}" if step.place else "such a door"
        return f"no walk from {node} reaches {what}" + (f" on the {step.side}" if step.side else "")
    if isinstance(step, Follow):
        return f"the corridor ahead of {node} does not go that way"
    if isinstance(step, Goal):
        return f"{step.place} cannot be reached from {node}"
    return "no way to do it"


def _impossible(found: Grounding, route: Route) -> Optional[str]:
    """With no destination named, the route words are all there is: a turn the map does not allow
    (leaving a room to the left when its door opens right) is an error, not a hint to bend."""
    for entry in found.trace:
        if str(entry.get("how", "")).startswith("no door to the"):
            side = entry["how"].rsplit(" ", 1)[-1]
            return (f"could not follow {entry['phrase']!r} from {entry['from']}: "
                    f"{entry['from']} has no door to the {side}")
    return None


def _to_named(found: Grounding, gi: GraphIndex, start: str, target: str, notes: list) -> Grounding:
    """The words name one place but the walk that fits them best ends elsewhere (a landmark remark
    read as a turn, a miscounted door, a door missing from the map): the name wins, and the plan is
    the shortest way there - people describe short routes."""
    path = gi.paths_from(start).get(target)
    if target == start or path is None:
        return found
    if found.goal is not None:
        notes.append(f"the walk that fits the words best ends at {found.goal}, not at the named "
                     f"{gi.places.display(target)}: took the shortest way there")
    else:
        notes.append(f"took the shortest way to the named {gi.places.display(target)}")
    trace = [{"phrase": "(named destination)", "from": start, "to": target, "how": "shortest way",
              "plan": [list(e) for e in path]}]
    return Grounding(list(path), target, found.penalty, [], [], False, [], trace)


def _through_a_room(found: Grounding, gi: GraphIndex, start: str, notes: list) -> Grounding:
    """A walk that goes into a room and out again on the way ("walk across the hall ... the door
    will be in front of you" read as across, back, across) is not what anyone describes: people give
    directions along the short way.  Keep where the walk ends; take the shortest way there."""
    inner = [v for _, _, v in found.edges[:-1]]
    if not any(gi.is_place(v) for v in inner):
        return found
    path = gi.paths_from(start).get(found.goal)
    if path is None or len(path) >= len(found.edges):
        return found
    notes.append(f"the walk that fits the words goes through {', '.join(v for v in inner if gi.is_place(v))} "
                 f"on the way: took the shortest way to {found.goal} instead")
    trace = found.trace + [{"phrase": "(no detours through rooms)", "from": start, "to": found.goal,
                            "how": "shortest way", "plan": [list(e) for e in path]}]
    return Grounding(list(path), found.goal, found.penalty, found.skipped, found.unasked, found.ambiguous,
                     found.alternatives, trace)


def translate(text: str, graph: Union[nx.DiGraph, GraphIndex], start: str, *, explain: bool = False) -> dict:
    """English -> ``{"instruction", "plan", "goal", "error", "ambiguous", "notes"}`` (+ ``ir``, ``trace``).

    The policy, in short: every phrase must be followed (loosely is fine: a miscounted door, a
    corridor followed round a bend).  When the words *name* the destination (pick out one place)
    and the walk gets there, the name decides: a turn the words leave out is filled in, and a single phrase the map
    cannot match (often a landmark remark read as a turn) is reported in ``notes`` rather than
    failing the whole direction.  Without a named destination the words are all there is, so a
    phrase that cannot be followed, a gap in the route, or an impossible exit is an ``error`` with
    an empty plan: nothing to execute."""
    gi = index(graph)
    result: dict = {"instruction": text, "plan": [], "goal": None, "error": None, "ambiguous": False,
                    "notes": []}
    route: Optional[Route] = None
    try:
        route = parse(text)
        _check_names(route, gi)
        found: Grounding = ground(route, gi, start)
    except BehavenavError as exc:
        result["error"] = str(exc)
        if explain:
            result["ir"] = route_to_dict(route) if route else None
            result["trace"] = {}
        return result
    dest = route.destination()
    # "Named" means the words pick out one place ("office 3", "the kitchen" on a map with one
    # kitchen), not a kind of place ("the office") that many doors fit.
    exact = {n for n, pen in gi.places.matches(dest).items() if pen == 0} if dest is not None else set()
    notes = result["notes"]
    if len(exact) == 1 and found.goal not in exact:
        found = _to_named(found, gi, start, next(iter(exact)), notes)
    named = len(exact) == 1 and found.goal in exact
    not_followed = [f"could not follow {route.steps[k].text!r} from {node}: {_why(route.steps[k], node, gi)}"
                    for k, node in found.skipped]
    if found.goal is None:
        result["error"] = f"no walk from {start} reaches a place"
    elif found.skipped and not (named and len(found.skipped) == 1):
        result["error"] = not_followed[0]
    elif found.unasked and not named:
        u, b, v = found.unasked[0]
        result["error"] = (f"the directions leave out a step: the nearest walk that fits needs "
                           f"'{b}' from {u} to {v}, which no phrase asks for")
    elif not named and (bad := _impossible(found, route)):
        result["error"] = bad
    else:
        found = _through_a_room(found, gi, start, notes)
        result["plan"] = [list(e) for e in found.edges]
        result["goal"] = found.goal
        result["ambiguous"] = found.ambiguous
        notes.extend(not_followed)
        for entry in found.trace:
            if str(entry.get("how", "")).startswith("no door to the"):
                notes.append(f"{entry['phrase']!r}: {entry['from']} has {entry['how']}; "
                             f"left the other way, towards the named destination")
        if found.unasked:
            notes.append("filled in what the words leave out: "
                         + ", ".join(f"{u} {b} {v}" for u, b, v in found.unasked))
        if found.ambiguous:
            notes.append(f"ambiguous: the words fit walks to {', '.join(found.alternatives[:5])} "
                         f"as well; took the shortest, to {found.goal}")
    if explain:
        result["ir"] = route_to_dict(route)
        result["trace"] = {"walk": found.trace, "penalty": found.penalty / 100,
                           "best_goal": found.goal, "alternatives": found.alternatives,
                           "best_plan": [list(e) for e in found.edges]}
    return result
