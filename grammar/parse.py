"""English directions -> route IR: the lark grammar (``directions.lark``) plus a Transformer.

The grammar recognises route phrases ("the second door on your left", "at the end of the hall",
"office 3") and groups them into clauses.  The Transformer turns each phrase into a small ``Part`` and
each clause into IR steps (see :mod:`grammar.ir`); :func:`normalize` then fixes up what only the whole
route shows (``turn left when you leave room 1`` = exit to the left).
"""
from __future__ import annotations

import functools
import re
import string
from dataclasses import replace
from pathlib import Path
from typing import NamedTuple, Optional

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import LarkError
from lark.lexer import Lexer

try:  # the regex parser, to find which characters a terminal can start with
    import re._constants as _C
    import re._parser as _sre
except ImportError:  # Python 3.10
    import sre_constants as _C  # type: ignore[no-redef]
    import sre_parse as _sre  # type: ignore[no-redef]

from agent.errors import BehavenavError
from grammar.ir import LAST, NEXT, Enter, Exit, Follow, Goal, Next, PlaceRef, Route, Step, Turn

GRAMMAR_PATH = Path(__file__).with_name("directions.lark")

_NUMBER_WORDS = {"zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6,
                 "seven": 7, "eight": 8, "nine": 9, "ten": 10}
_ORDINALS = {"fir": 1, "fis": 1, "1st": 1, "sec": 2, "2nd": 2, "thi": 3, "3rd": 3, "fou": 4, "for": 4, "4th": 4,
             "fif": 5, "5th": 5, "six": 6, "6th": 6, "sev": 7, "7th": 7, "eig": 8, "8th": 8,
             "nin": 9, "9th": 9, "ten": 10, "10t": 10}
_VERBS = {"EXIT": "exit", "ENTER": "enter", "TURN": "turn", "AROUND": "around", "GO": "go", "FOLLOW": "follow",
          "CROSS": "cross", "IS": "is", "REACH": "reach", "START": "start", "ASIDE": "aside",
          "WITH": "with"}
_KINDS = {"OFFICE": "office", "ROOM": "room", "KITCHEN": "kitchen", "BATHROOM": "bathroom",
          "MEETING": "meeting room", "PRINTER_ROOM": "printer room", "LIBRARY": "library", "LAB": "lab"}
#: verbs that never start a new step on their own ("is", "reach" only bind what surrounds them)
_BINDING_VERBS = {"is", "reach", "around"}


class Part(NamedTuple):
    """One recognised phrase: a tag, its value and its character span in the instruction."""

    tag: str
    value: object
    start: int
    end: int


def _span(items) -> tuple[int, int]:
    """Character span of a phrase: from its first child to its last (children are in text order)."""
    first = last = None
    for item in items:
        if item is not None:
            if first is None:
                first = item
            last = item
    if first is None:
        return 0, 0
    start = first.start_pos if isinstance(first, Token) else first.start
    end = last.end_pos if isinstance(last, Token) else last.end
    return start, end


def _number(text: str) -> int:
    text = text.lower()
    return int(text) if text.isdigit() else _NUMBER_WORDS[text]


def _ordinal(tok: Token) -> object:
    if tok.type == "NEXT":
        return NEXT
    if tok.type == "LAST":
        return LAST
    if tok.type == "ANOTHER":
        return "another"
    return _ORDINALS.get(tok.value.lower()[:3], 1)


def _side(tok: Token) -> str:
    return {"LEFT": "left", "RIGHT": "right", "STRAIGHT": "straight",
            "ACROSS_FROM": "across_from",
            "BESIDE": "left_of" if "left" in tok.value.lower() else "right_of"}.get(tok.type, "across")


@v_args(inline=True)
class _ToParts(Transformer):
    """Tree -> Parts (one per phrase), grouped by clause and sentence.  Stateless, so lark can run
    it while parsing (no tree is built)."""

    def _mk(self, tag: str, value: object, *items) -> Part:
        return Part(tag, value, *_span(items))

    def verb(self, tok):
        return self._mk("verb", _VERBS[tok.type], tok)

    def side(self, tok):
        return self._mk("side", _side(tok), tok)

    def ordinal(self, tok):
        return self._mk("ord", _ordinal(tok), tok)

    def kind(self, tok):
        return self._mk("kind", _KINDS[tok.type], tok)

    def place(self, first, number=None):
        if isinstance(first, Token):  # PLACE_ID such as O-3
            ident = first.value.upper()
            kind = {"O": "office", "R": "room", "K": "kitchen", "B": "bathroom", "H": "hall"}[ident[0]]
            digits = "".join(ch for ch in ident if ch.isdigit())
            return self._mk("place", PlaceRef(kind, digits, ident), first)
        num = str(_number(number.value)) if number is not None else None
        return self._mk("place", PlaceRef(first.value, num), first, number)

    def door(self, *items):
        info = {"ordinal": None, "kind": None, "side": None}
        for item in items:
            if isinstance(item, Part):
                if item.tag == "ord":
                    info["ordinal"] = item.value
                elif item.tag == "kind":
                    info["kind"] = item.value
                elif item.tag == "side":
                    if item.value in ("left_of", "right_of"):  # "the door to the right of the bed"
                        info["beside"] = item.value[:-3]
                    else:
                        info["side"] = "across" if item.value == "across_from" else item.value
        if info["kind"] is None and info["side"] is not None and not any(
                isinstance(i, Token) for i in items):
            ordinal, side = items[0], items[-1]
            if side.start - ordinal.end > 3:  # "the third on the right" or "another sofa on the left"?
                info["gap"] = (ordinal.end, side.start)  # decided with the text (_Features)
            return self._mk("nth_side", info, *items)  # "the second left": a door or a corridor
        return self._mk("door", info, *items)

    def count(self, num, what=None):
        if isinstance(what, Part):
            tag = what.tag
        else:
            tag = {None: "number", "JUNCTION": "junction"}.get(getattr(what, "type", None), "door")
        return self._mk("count", (_number(num.value), tag), num, what)

    def hall_ref(self, first, second=None):
        if isinstance(first, Token) and first.type == "BIG_ROOM":
            return self._mk("hall", {"ref": None, "ordinal": None}, first)
        if isinstance(first, Part):  # ordinal HALL
            return self._mk("hall", {"ref": None, "ordinal": first.value}, first, second)
        num = str(_number(second.value)) if second is not None else None
        ref = PlaceRef("hall", num) if num is not None else None
        return self._mk("hall", {"ref": ref, "ordinal": None}, first, second)

    def corridor(self, *items):
        info = {"ordinal": None, "side": None}
        for item in items:
            if isinstance(item, Part):
                info["ordinal" if item.tag == "ord" else "side"] = item.value
        return self._mk("corridor", info, *items)

    def junction(self, *items):
        ords = [i.value for i in items if isinstance(i, Part)]
        return self._mk("junction", ords[0] if ords else None, *items)

    def end(self, tok):
        return self._mk("end", None, tok)

    def _relation(self, tag, tok, obj=None):
        return self._mk(tag, obj, tok, obj)

    def at(self, tok, obj=None):
        return self._relation("at", tok, obj)

    def until(self, tok, obj=None):
        return self._relation("until", tok, obj)

    def through(self, tok, obj=None):
        return self._relation("through", tok, obj)

    def past(self, tok, obj=None):
        return self._relation("past", tok, obj)

    def before(self, tok, obj=None):
        return self._relation("before", tok, obj)

    def after(self, tok, obj=None):
        return self._relation("after", tok, obj)

    def to(self, tok, obj=None):
        if obj is not None and obj.tag == "side":  # "exit to the left" is just a side
            return obj
        return self._relation("to", tok, obj)

    def immediate(self, tok):
        return self._mk("immediate", None, tok)

    def all_the_way(self, tok):
        return self._mk("until", Part("end", None, tok.start_pos, tok.end_pos), tok)

    def again(self, tok):
        return self._mk("again", None, tok)

    def away(self, tok):
        return self._mk("away", None, tok)

    def clause(self, *parts):
        return list(parts)

    def sentence(self, *clauses):
        return [c for c in clauses if isinstance(c, list)]

    def start(self, *sentences):
        return [s for s in sentences if isinstance(s, list)]


# ------------------------------------------------------------------ clause -> steps

_LANDMARK_RELATIONS = ("past", "before", "after")
#: what may stand between an ordinal and its side: "the third (one) on the right", "the 2nd down on your left"
_ORDINAL_GAP = re.compile(r"(\s|[-,]|\b(on|to|the|your|one|down|in|at)\b)*", re.I)
#: sides that place a door by a landmark: "across from the TV", "to the right of the bed"
_BESIDE_LANDMARK = ("across_from", "left_of", "right_of")
_LOCATIONS = ("end", "junction", "hall")


def _sentence_steps(clauses: list[list[Part]], text: str) -> list[Step]:
    """Steps of one sentence.  A clause that only says where ("at the end of the corridor,") belongs
    to the next one; a remark ("if you pass the shoes ...", "office 9 has a printer") ends the sentence."""
    steps: list[Step] = []
    carry: list[Part] = []
    placed = False  # a carried clause placed what follows by a landmark ("after passing the sofa, ...")
    listing = False  # inside "walk past the window on the left and Office-7 on the right"
    for parts in clauses:
        aside = None
        for i, p in enumerate(parts):
            if p.tag == "verb" and p.value in ("aside", "with"):  # a remark to the end of the sentence /
                aside = i if p.value == "aside" else None     # a description to the end of the clause
                parts = parts[:i]
                break
        parts = [p for p in carry if p.tag not in _LANDMARK_RELATIONS or (
            isinstance(p.value, Part) and p.value.tag in ("junction", "hall"))] \
            + _drop_intensifiers(_drop_start(parts), text)
        carry = []
        if parts and not any(p.tag == "verb" for p in parts) and all(
                p.tag in ("at", "after", "before", "past", "immediate", "hall", "corridor", "end", "junction")
                or (p.tag == "side" and p.value not in ("left", "right")) for p in parts):
            carry = parts
            placed = placed or any(_is_landmark_relation(p) for p in parts)
            continue
        if listing and parts and not any(p.tag == "verb" for p in parts):
            continue  # more landmarks of the same list
        listing = False
        for group in _split(parts):
            group_steps, listing = _group_steps(group, text)
            if placed and group_steps:
                group_steps[0] = by_landmark(group_steps[0])
                placed = False
            steps.extend(group_steps)
        if aside is not None:
            break
    if steps and any(_is_landmark_relation(p) for p in carry) and getattr(steps[-1], "ordinal", 0) is None:
        # "door is on the left, just past the sink" (but "the next door on the right, just past a
        # sink" counted already: the landmark only confirms it)
        steps[-1] = by_landmark(steps[-1])
    return steps


def _is_landmark_relation(p: Part) -> bool:
    """'past the sofa', 'just before the fridge', 'after passing between the TV and the clock': a
    place given by a landmark (not 'past two doors', 'after the corner', 'before hall 1')."""
    return p.tag in _LANDMARK_RELATIONS and (p.value is None or p.value.tag == "side")


def by_landmark(step: Step) -> Step:
    """A door placed by a landmark is not counted from here: "after the sofa, the next door on the
    left" is *some* door on the left further on.  An explicit count ("the second door ... just past
    the sofa") still counts from here; other steps are unchanged."""
    if isinstance(step, Enter) and (step.ordinal is None or isinstance(step.ordinal, Next)):
        return replace(step, ordinal=None, landmark=True)
    return step


def _drop_start(parts: list[Part]) -> list[Part]:
    """'start in room 2 and ...': where you start is not a step (the walk starts at --start)."""
    for i, part in enumerate(parts):
        if part.tag == "verb" and part.value == "start":
            rest = parts[i + 1:]
            nxt = next((j for j, p in enumerate(rest) if p.tag == "verb"), len(rest))
            return parts[:i] + rest[nxt:]
    return parts


def _split(parts: list[Part]) -> list[list[Part]]:
    """Cut a clause where a new verb follows content: 'take left out of office 3' -> [take left] [out of office 3]."""
    groups: list[list[Part]] = [[]]
    has_verb = has_content = False
    for part in parts:
        cur = groups[-1]
        if (part.tag == "verb" and part.value not in _BINDING_VERBS
                and has_content
                and has_verb  # "at the end of the hall take a right": one step
                and not (part.value in ("enter", "cross") and _turn_only(cur))):  # "turn right into office 6"
            groups.append([part])
            has_verb, has_content = True, False
        else:
            cur.append(part)
            if part.tag == "verb":
                has_verb = True
            else:
                has_content = True
    return [g for g in groups if g]


def _turn_only(cur: list[Part]) -> bool:
    """'turn right into office 6', 'turn right at the next door to enter room 1': one entry, not two steps."""
    verbs = [p.value for p in cur if p.tag == "verb"]
    return bool(verbs) and verbs[-1] in ("turn", "go", "follow") and all(
        p.tag in ("verb", "side", "nth_side", "immediate", "ord", "door") + _LANDMARK_RELATIONS
        or (p.tag in ("at", "to") and (p.value is None or p.value.tag in ("door", "side", "nth_side")))
        for p in cur)


def _drop_intensifiers(parts: list[Part], text: str) -> list[Part]:
    """'right past the clock', 'right before the vase', 'the door right across the hall': 'right'
    means 'just', not a side.

    Only when 'right' directly precedes the next route word and follows no turn verb and no
    'the'/'your' ("the door on the right just past the tv" keeps its side)."""
    out = []
    for i, part in enumerate(parts):
        nxt = parts[i + 1] if i + 1 < len(parts) else None
        if part.tag == "door" and part.value["side"] == "right" and nxt is not None \
                and (nxt.tag in ("past", "before", "after") or (nxt.tag == "side" and nxt.value == "across")) \
                and not text[part.end:nxt.start].strip() \
                and re.fullmatch(r"\S+\s+right", text[part.start:part.end], re.I):
            part = Part("door", dict(part.value, side=None), part.start, part.end)  # "the door right across / past"
        elif (part.tag == "side" and part.value == "right" and nxt is not None
                and (nxt.tag in ("past", "before", "after", "at", "away", "immediate", "until")
                     or (nxt.tag == "side" and nxt.value == "across"))  # "the room right across the hall"
                and not text[part.end:nxt.start].strip()
                and not re.search(r"\b(the|your|to|on)\s*$", text[max(0, part.start - 6):part.start], re.I)
                and not _after_turn_verb(parts, i)
                and not (i == 0 and re.search(r"(\bthen|\band|,)\s*$", text[max(0, part.start - 8):part.start], re.I))):
            if nxt.tag == "away":
                out.append(Part("immediate", None, part.start, nxt.end))
            continue
        if part.tag != "away":
            out.append(part)
    return out


def _after_turn_verb(parts: list[Part], i: int) -> bool:
    """'turn right after the bike', 'a quick right after the fridge': here 'right' is the turn."""
    if i == 0:
        return False
    prev = parts[i - 1]
    return prev.tag in ("immediate", "ord") or (prev.tag == "verb" and prev.value in ("turn", "go", "follow", "exit"))


class _Features:
    """What one verb group says, pulled out of its phrases (nested ones included)."""

    def __init__(self, group: list[Part], text: str = ""):
        self.verbs = [p.value for p in group if p.tag == "verb"]
        self.sides: list[str] = []
        self.door: Optional[dict] = None
        self.corridor: Optional[dict] = None
        self.places: list[tuple[int, PlaceRef]] = []
        self.hall: Optional[PlaceRef] = None
        self.has_hall = False
        self.at: Optional[str] = None
        self.until: Optional[str] = None
        self.through: Optional[str] = None
        self.ordinal: object = None  # of a junction ("the second corner")
        self.doors_passed: Optional[int] = None
        self.doors_down: Optional[int] = None  # "4 doors down" (not "past 4 doors")
        tags = {p.tag for p in group}
        self.immediate = "immediate" in tags
        self.after_where: Optional[str] = None
        # "across the hallway" (the door facing you), not "the opposite corridor"
        self.across_word = "side" in tags and any(
            p.tag == "side" and p.value == "across" and "cross" in text[p.start:p.end].lower() for p in group)
        self.again = "again" in tags or any(
            p.tag in ("ord", "nth_side", "door", "corridor") and _ordinal_of(p) == "another" for p in group)
        landmark = False  # after "past the sofa", "on your left" and "the door" describe the sofa
        side_landmark = False  # after "until you see the clock", "on your left" is the clock's
        bound = False  # after "until"/"reach", a location is where the walk stops
        self.by_landmark = False  # a door placed by a landmark, not counted ("the door past the sofa")
        self.beside: Optional[str] = None  # "the door to the right of the bed"
        until_landmark = False
        for i, p in enumerate(group):
            if p.tag == "verb":
                if p.value == "reach":
                    bound = side_landmark = True
                elif p.value == "is":  # "just past the chair on the left is Office-1"
                    landmark = False
                    if i and group[i - 1].tag == "place" and (i - 1, group[i - 1].value) not in self.places:
                        self.places.append((i - 1, group[i - 1].value))  # "past the printer office 10 is ..."
                else:
                    landmark = side_landmark = False
                continue
            if p.tag in ("after", "past") and isinstance(p.value, Part) and p.value.tag in ("junction", "hall"):
                self.after_where = p.value.tag  # "the first door after the corner": turn it first
                continue
            if p.tag in _LANDMARK_RELATIONS or (p.tag == "side" and p.value in _BESIDE_LANDMARK):
                if p.tag == "side" and p.value != "across_from":
                    self.beside = self.beside or p.value[:-3]
                elif p.tag == "side" and not side_landmark:
                    self.sides.append("across")
                landmark = side_landmark = True
                bound = False  # "to enter Room-5 directly across from Office-8": Office-8 is a landmark
                self.by_landmark = self.by_landmark or _is_landmark_relation(p)
                obj = p.value
                if isinstance(obj, Part) and obj.tag == "count" and obj.value[1] == "door":
                    self.doors_passed = obj.value[0]
                continue
            if p.tag == "count" and p.value[1] == "door":
                self.doors_passed = p.value[0]
                if text[p.start:p.end].lower().endswith("down"):
                    self.doors_down = p.value[0]
                continue
            rel = p.tag if p.tag in ("at", "until", "to", "through") else None
            obj = p.value if rel else p
            if rel == "until":
                bound = side_landmark = True
                until_landmark = until_landmark or p.value is None  # "until you see the clock"
            elif rel == "to":
                bound = True
            if not isinstance(obj, Part):
                continue
            if rel == "through" and obj.tag not in _LOCATIONS + ("door", "nth_side"):
                continue  # "through the photo and bike", "through the large room": landmarks
            if obj.tag == "nth_side" and "gap" in obj.value and not _ORDINAL_GAP.fullmatch(
                    text[obj.value["gap"][0]:obj.value["gap"][1]]):
                obj = Part("side", obj.value["side"], obj.value["gap"][1], obj.end)  # "another sofa on the left"
            self._take(i, obj, rel, landmark, side_landmark, bound)
        self.ends_in_landmark = landmark
        self.by_landmark = self.by_landmark or (until_landmark and self.until is None)
        self.junction_named = "junction" in tags or self.at == "junction"

    def _take(self, i: int, obj: Part, rel: Optional[str], landmark: bool, side_landmark: bool,
              bound: bool) -> None:
        tag = obj.tag
        if tag == "side":
            if not side_landmark:
                self.sides.append("across" if obj.value == "across_from" else obj.value)
        elif tag in ("door", "nth_side"):
            if self.door is None and not landmark:
                self.door = dict(obj.value, nth_side=(tag == "nth_side"))
        elif tag == "corridor":
            if self.corridor is None:
                self.corridor = obj.value
        elif tag == "place":
            if not landmark or bound:  # "past the sofa to Office-10", "past Room-4 until reaching Office-1"
                self.places.append((i, obj.value))
        elif tag in _LOCATIONS:
            if tag == "hall":
                self.has_hall = True
                self.hall = self.hall or obj.value["ref"]
            if tag == "junction" and obj.value is not None:
                self.ordinal = obj.value
            if rel == "through":
                self.through = tag if tag != "end" else None
            elif rel == "at" and not bound:
                self.at = self.at or tag
            elif bound or rel in ("until", "to"):
                self.until = self.until or tag
            elif rel is None and tag == "end":
                self.at = self.at or tag

    @property
    def lr(self) -> list[str]:
        out = [s for s in self.sides if s in ("left", "right")]
        for info in (self.door, self.corridor):
            if info and info.get("side") in ("left", "right") and not out:
                out.append(info["side"])
        return out


def _ordinal_of(p: Part) -> object:
    return p.value if p.tag == "ord" else p.value.get("ordinal") if isinstance(p.value, dict) else None


def _group_steps(group: list[Part], text: str) -> tuple[list[Step], bool]:
    """The meaning of one verb group, and whether it ends listing landmarks."""
    f = _Features(group, text)
    if group[0].tag == "before" and group[0].value is None:
        return [], False  # "before you turn the corner, ...": a bound, not a step
    steps = _steps_of(group, f, text)
    if f.after_where == "hall" and steps and isinstance(steps[0], Follow) and steps[0].through is None:
        # "continue down the corridor past the open area until it ends": through the hall first
        steps = [Follow(through="hall", text=steps[0].text)] + steps
    elif f.after_where and steps and isinstance(steps[0], (Enter, Turn)):
        words = text[group[0].start:group[-1].end]
        first: Step = Turn(None, "junction", text=words) if f.after_where == "junction" \
            else Follow(through="hall", text=words)
        steps = [first] + steps
    if f.by_landmark:
        steps = [by_landmark(s) for s in steps]
    return steps, f.ends_in_landmark


def _steps_of(group: list[Part], f: "_Features", text: str) -> list[Step]:
    """The order of the tests below is which reading wins."""
    words = text[group[0].start:group[-1].end]
    verbs, lr = f.verbs, f.lr
    across = "across" in f.sides or ("straight" in f.sides and "exit" in verbs)

    if "exit" in verbs:
        k = verbs.index("exit")
        exit_at = next(i for i, p in enumerate(group) if p.tag == "verb" and p.value == "exit")
        start_place = next((pl for i, pl in f.places if i > exit_at), None)
        if "enter" in verbs[k:]:
            enter_at = next(i for i, p in enumerate(group) if p.tag == "verb" and p.value == "enter")
            later = [pl for i, pl in f.places if i > enter_at]
            side = "across" if across else None
            return [Exit(side or (lr[0] if lr else None), start_place, words),
                    Enter(side, None, later[-1] if later else None, words)]
        return [Exit("across" if across else (lr[0] if lr else None), start_place, words)]

    door = f.door
    # "Room-0, which is the room right after the computer": the name, not the kind said after it
    named = [pl for _, pl in f.places if pl.number is not None or pl.ident]
    dest = named[-1] if named else f.places[-1][1] if f.places else None
    if ("cross" in verbs or f.across_word) and dest is not None and dest.kind == "room" and dest.number is None \
            and door is None and "enter" not in verbs:
        dest = None  # "cross the room to the next corridor": the hall
        f.has_hall = True
    if f.across_word and f.corridor and door is None and dest is None and not lr:
        return [Enter("across", None, None, words)]  # "go straight across the hallway"
    if door and door["nth_side"] and dest is None and "enter" not in verbs:
        ordinal = None if door["ordinal"] == "another" else door["ordinal"]
        return [Turn(door["side"], f.at, ordinal, f.immediate, f.hall, words, f.again)]
    if f.doors_down and lr and door is None and "turn" not in verbs:
        return [Enter(lr[0], f.doors_down, dest, words)]  # "your destination is 4 doors down on the left"
    wants_in = "enter" in verbs or door is not None or dest is not None
    if wants_in and (door is not None or dest is not None or not (f.corridor or f.has_hall or f.junction_named)):
        side = (door["side"] if door and door["side"] else None) or (lr[0] if lr else None)
        if side is None and ("across" in f.sides or "straight" in f.sides):
            side = "across"
        ordinal = door["ordinal"] if door else None
        if ordinal == "another":
            ordinal = None
        if dest is None and door and door["kind"] not in (None, "room"):
            dest = PlaceRef(door["kind"])
        beside = f.beside or (door or {}).get("beside")
        if beside and side in (None, beside) and ordinal is None:
            return [Enter(beside, None, dest, words, beside=True)]  # "the door to the right of the bed"
        if door is None and dest is not None and side is None and "enter" not in verbs:
            return [Goal(dest, words)]
        return [Enter(side, ordinal, dest, words)]

    crossing = "cross" in verbs or f.through is not None or (across and f.has_hall)
    if crossing or ("enter" in verbs and f.has_hall and not lr):
        where = "junction" if f.through == "junction" and not f.has_hall and "cross" not in verbs else "hall"
        if lr:
            return [Turn(lr[0], "hall" if where == "hall" else None, None, f.immediate, f.hall, words)]
        if "enter" in verbs and not crossing:
            return [Follow(until="hall", hall=f.hall, text=words)]
        return [Follow(through=where, hall=f.hall, text=words)]

    if lr and verbs and all(v == "is" for v in verbs) and not (f.at or f.corridor or f.has_hall):
        return [Enter(lr[0], None, None, words)]  # "it will be on the right"
    if lr and (verbs or f.at or f.until or f.immediate or f.ordinal or f.corridor):
        ordinal = f.ordinal
        if ordinal is None and f.corridor and f.corridor.get("ordinal") is not None:
            ordinal = f.corridor["ordinal"]
        if ordinal == "another":
            ordinal = None
        turn = Turn(lr[0], f.at, ordinal, f.immediate, f.hall, words, f.again)
        if f.until and not f.at:  # "make a right until the corridor ends": turn, then go to the end
            return [turn, Follow(until=f.until, hall=f.hall, text=words)]
        return [turn]

    corners = next((p.value[0] for p in group if p.tag == "count" and p.value[1] == "junction"), None)
    if corners and not lr and 0 < corners <= 4:  # "take two corners"
        return [Turn(None, "junction", text=words, again=True) for _ in range(corners)]
    if ("turn" in verbs or "around" in verbs) and f.junction_named and not lr:
        return [Turn(None, "junction", f.ordinal if isinstance(f.ordinal, int) else None, f.immediate, None, words)]
    if f.until is not None or f.doors_passed is not None:
        return [Follow(until=f.until, doors=f.doors_passed, hall=f.hall, text=words)]
    if not verbs and len(group) == 1 and lr and re.search(
            r"\bto\s+(the|your)\s+$", text[max(0, group[0].start - 9):group[0].start], re.I):
        return [Turn(lr[0], text=words)]  # "out the door and to the right"
    if not verbs:
        return []  # "... the clock to your right": a side with no verb describes a landmark
    return [Follow(text=words, landmark=f.by_landmark)]


# ------------------------------------------------------------------ route-level fix-ups

def normalize(steps: list[Step]) -> list[Step]:
    """Merge what belongs together across clauses.

    * ``turn left when you leave room 1`` / ``exit the office and take a left`` -> one Exit(left)
    * a second "exit" (``walk into hall 0, exit on the right``) is a turn, not leaving a room
    * ``... enter the first door on the left. This is Room 6`` names the place of that door
    * plain ``go straight``/``continue`` steps carry no constraint and are dropped
    """
    out: list[Step] = []
    first_exit = next((i for i, s in enumerate(steps) if isinstance(s, Exit)), None)
    if first_exit:  # "The kitchen is next door. Exit room 4 and ...": the destination, said first
        head = [Goal(s.place, s.text) for s in steps[:first_exit] if isinstance(s, (Enter, Goal)) and s.place]
        steps = [s for s in steps[:first_exit] if not isinstance(s, (Enter, Goal))] + steps[first_exit:] + head
    placed = False  # "walk until you pass the window. Enter the next door on the left"
    for step in steps:
        if isinstance(step, Follow) and step in (Follow(text=step.text), Follow(text=step.text, landmark=True)):
            placed = step.landmark
            continue
        if placed:
            step, placed = by_landmark(step), False
        prev = out[-1] if out else None
        if isinstance(step, Exit):
            if any(isinstance(s, Exit) for s in out) or (out and not _only_turn(out)):
                if step.side in ("left", "right"):
                    out.append(Turn(step.side, text=step.text))
                continue
            if isinstance(prev, Turn) and step.side is None:
                out[-1] = Exit(prev.side, step.place, f"{prev.text} {step.text}")
                continue
        if (isinstance(step, Turn) and isinstance(prev, Exit) and prev.side is None and len(out) == 1
                and step.at is None and step.ordinal is None):
            out[-1] = Exit(step.side, prev.place, f"{prev.text} {step.text}")
            continue
        if isinstance(step, Enter) and isinstance(prev, Enter) and step.ordinal is None and (
                step.place is None or step.place.kind == "room" and step.place.number is None):
            continue  # "... the next room on the right and enter", "take a right into that room"
        if isinstance(step, (Goal, Enter)) and isinstance(prev, Enter) and step.place is not None \
                and (isinstance(step, Goal) or (step.side is None and step.ordinal is None)):
            if prev.place is None:  # "enter the first door on the left. This is Room 6"
                out[-1] = replace(prev, place=step.place, text=f"{prev.text} {step.text}")
                continue
            if prev.place == step.place:
                continue
        if isinstance(step, Goal) and isinstance(prev, Goal) and prev.place == step.place:
            continue
        if isinstance(step, Turn) and isinstance(prev, Turn) and step.ordinal not in (None, LAST, 1):
            # "around the first corner to the left, then around the second corner": the next one
            step = Turn(step.side, step.at, None, step.immediate, step.hall, step.text, step.again)
        if (isinstance(step, Enter) and step.place is None and (step.ordinal or step.side)
                and isinstance(prev, Enter) and prev.place is not None and prev.ordinal is None
                and prev.side in (None, step.side)):  # "turn into Office-5, the second door on the right"
            out[-1] = replace(step, place=prev.place, text=f"{prev.text} {step.text}")
            continue
        if (isinstance(step, Enter) and step.place is None and step.ordinal is None and step.side
                and isinstance(prev, (Enter, Goal)) and prev.place is not None
                and getattr(prev, "side", None) is None and getattr(prev, "ordinal", None) is None):
            out[-1] = replace(step, place=prev.place, text=f"{prev.text} {step.text}")  # "... It is on the right"
            continue
        out.append(step)
    # "enter a large, open area called Hall-0": a bare "enter" that leads nowhere in particular
    return [s for i, s in enumerate(out)
            if not (isinstance(s, Enter) and replace(s, landmark=False) == Enter(text=s.text) and i < len(out) - 1)]


def _only_turn(steps: list[Step]) -> bool:
    return len(steps) == 1 and isinstance(steps[0], Turn) and steps[0].at is None and steps[0].ordinal is None


# ------------------------------------------------------------------ entry points

_ASCII_LOWER = str.maketrans(string.ascii_uppercase, string.ascii_lowercase)
#: where a token may start: a run of letters, a run of digits, or one other visible character
_STARTS = re.compile(r"[a-z']+|[0-9]+|[^\sa-z0-9']|\n")


class KeywordLexer(Lexer):
    """A scanner over the grammar's own terminals that never makes tokens for filler words.

    Lark's lexers try every terminal at every token and make a token even for ignored words; most
    words in directions are filler, so this scanner looks only at word starts, tries only the
    terminals that can begin with that word's first letter, and skips what matches none.  The
    vocabulary stays in ``directions.lark``: the regexes are built from its terminals, in lark's
    own order (priority, then length), minus WORD and %ignore."""

    def __init__(self, lexer_conf):
        terminals = [t for t in lexer_conf.terminals if t.name not in lexer_conf.ignore]
        terminals.sort(key=lambda t: (-t.priority, -t.pattern.max_width, t.name))
        by_char: dict[str, list[str]] = {}
        for t in terminals:
            chars = _first_chars(t.pattern.value)
            for c in chars if chars is not None else _ALL_CHARS:
                by_char.setdefault(c, []).append(rf"(?P<{t.name}>{t.pattern.value})")
        self.by_char = {c: re.compile("|".join(alts)) for c, alts in by_char.items()}

    def lex(self, data: str):
        text = data.translate(_ASCII_LOWER)  # same length, so positions match ``data``
        end = 0
        by_char = self.by_char
        for m in _STARTS.finditer(text):
            pos = m.start()
            if pos < end:
                continue
            rx = by_char.get(text[pos])
            if rx is None:
                continue
            k = rx.match(text, pos)
            if k is None:
                continue
            end = k.end()
            yield Token(k.lastgroup, data[pos:end], pos, end_pos=end)


_ALL_CHARS = set(string.ascii_lowercase + string.digits + string.punctuation + "\n")


def _first_chars(pattern: str) -> Optional[set[str]]:
    """The characters a match of ``pattern`` can start with (None: could be anything)."""
    chars, nullable = _first(list(_sre.parse(pattern)))
    return None if chars is None or nullable else chars


def _first(items) -> tuple[Optional[set[str]], bool]:
    chars: set[str] = set()
    for op, av in items:
        if op is _C.LITERAL:
            return chars | {chr(av)}, False
        if op is _C.IN:
            for o, a in av:
                if o is _C.LITERAL:
                    chars.add(chr(a))
                elif o is _C.RANGE:
                    chars.update(chr(x) for x in range(a[0], a[1] + 1))
                elif o is _C.CATEGORY and a is _C.CATEGORY_DIGIT:
                    chars.update(string.digits)
                else:
                    return None, False
            return chars, False
        if op is _C.SUBPATTERN or op is _C.BRANCH:
            alts = [av[3]] if op is _C.SUBPATTERN else av[1]
            nullable = False
            for alt in alts:
                f, n = _first(list(alt))
                if f is None:
                    return None, False
                chars |= f
                nullable |= n
            if not nullable:
                return chars, False
        elif op is _C.MAX_REPEAT or op is _C.MIN_REPEAT:
            lo, _, sub = av
            f, n = _first(list(sub))
            if f is None:
                return None, False
            chars |= f
            if lo > 0 and not n:
                return chars, False
        elif op is not _C.AT and op is not _C.ASSERT and op is not _C.ASSERT_NOT:
            return None, False
    return chars, True


@functools.lru_cache(maxsize=1)
def parser() -> Lark:
    """The compiled LALR parser (built once per process: compiling costs far more than parsing)."""
    return Lark(GRAMMAR_PATH.read_text(encoding="utf-8"), parser="lalr", lexer=KeywordLexer,
                transformer=_ToParts(), maybe_placeholders=False)


def parse_tree(text: str):
    """The raw lark tree (for ``--explain`` and debugging)."""
    return _tree_parser().parse(text)


@functools.lru_cache(maxsize=1)
def _tree_parser() -> Lark:
    return Lark(GRAMMAR_PATH.read_text(encoding="utf-8"), parser="lalr", lexer=KeywordLexer,
                maybe_placeholders=False)


def parse(text: str) -> Route:
    """English directions -> Route.  Raises BehavenavError for input with no route words."""
    if not isinstance(text, str):
        raise BehavenavError("an instruction must be text")
    if not text.strip():
        raise BehavenavError("empty instruction: say where to go, e.g. 'exit the office and turn left'")
    try:
        sentences = parser().parse(text)
    except LarkError as exc:  # the grammar is total over its tokens; this is a safety net
        raise BehavenavError(f"could not parse the instruction: {str(exc).splitlines()[0]}") from None
    steps = normalize([step for clauses in sentences for step in _sentence_steps(clauses, text)])
    if not steps:
        raise BehavenavError(
            f"no directions found in {text.strip()[:60]!r}: expected words like 'exit', 'turn left', "
            "'enter the second door on the right', 'go to office 3'")
    return Route(tuple(steps), text)
