"""English -> route IR: what the grammar and Transformer make of the phrases people use."""
from __future__ import annotations

import pytest

from agent.errors import BehavenavError
from grammar.ir import LAST, Enter, Exit, Follow, Goal, PlaceRef, Turn
from grammar.parse import parse, parse_tree, parser


def kinds(text: str) -> list[str]:
    return [type(s).__name__ for s in parse(text).steps]


def test_exit_and_turn_merge_into_one_exit():
    (step,) = parse("exit the office and take a left").steps
    assert isinstance(step, Exit) and step.side == "left"
    (step,) = parse("Go out, turn right.").steps
    assert isinstance(step, Exit) and step.side == "right"
    (step,) = parse("Turn left when you leave Room-1").steps
    assert step == Exit("left", PlaceRef("room", "1"), step.text)


def test_exit_side_in_many_wordings():
    for text, side in [("exit to the left", "left"), ("Take a right out of Office 3", "right"),
                       ("leave the room turning left", "left"), ("exit right", "right")]:
        (step,) = parse(text).steps
        assert isinstance(step, Exit) and step.side == side, text


def test_follow_until_the_end_and_past_doors():
    steps = parse("exit left, follow the corridor until the end, then turn right").steps
    assert steps[1] == Follow(until="end", text=steps[1].text)
    assert isinstance(steps[2], Turn) and steps[2].side == "right"
    steps = parse("walk down the hallway past two doors").steps
    assert [type(s) for s in steps] == [Follow] and steps[0].doors == 2


def test_straight_through_the_intersection_and_the_hall():
    (step,) = parse("keep going straight through the intersection").steps
    assert step.through == "junction"
    (step,) = parse("cross hall 1").steps
    assert step.through == "hall" and step.hall == PlaceRef("hall", "1")


def test_turns_at_ends_junctions_and_halls():
    (step,) = parse("at the end of the hall take a right").steps
    assert step == Turn("right", "end", text=step.text)
    (step,) = parse("turn left at the second intersection").steps
    assert (step.side, step.at, step.ordinal) == ("left", "junction", 2)
    steps = parse("cross the hall and take the corridor on the left").steps
    assert isinstance(steps[0], Follow) and steps[0].through == "hall"
    assert isinstance(steps[1], Turn) and steps[1].side == "left"
    (step,) = parse("turn to your right as you cross Hall-0").steps
    assert (step.side, step.at) == ("right", "hall")


def test_entering_by_ordinal_side_and_name():
    (step,) = parse("enter the second door on your left").steps
    assert (step.side, step.ordinal, step.place) == ("left", 2, None)
    (step,) = parse("the kitchen is the third room on the right").steps
    assert step == Enter("right", 3, PlaceRef("kitchen"), step.text)
    (step,) = parse("go into the room directly across").steps
    assert isinstance(step, Enter) and step.side == "across"
    (step,) = parse("take the last door on the right before the hall").steps
    assert step.ordinal == LAST and step.side == "right"
    (step,) = parse("Office-9 will be the first door on the left").steps
    assert step == Enter("left", 1, PlaceRef("office", "9"), step.text)


def test_destinations_by_name():
    assert parse("go to office 8").steps == (Goal(PlaceRef("office", "8"), "go to office 8"),)
    (step,) = parse("to the kitchen").steps
    assert isinstance(step, Goal) and step.place == PlaceRef("kitchen")
    assert parse("Exit room 2 and turn left. Enter Office-5 on the right.").destination() == PlaceRef("office", "5")


def test_clauses_joined_by_and_then_commas_and_sentences():
    assert kinds("Exit the office, turn right, then at the intersection turn left and enter the "
                 "first door on the right. Office 5 is there.") == ["Exit", "Turn", "Enter"]


def test_case_punctuation_filler_and_misspellings_do_not_matter():
    plain = parse("exit the office turn left follow the corridor until the end turn right "
                  "enter the second door on the left").steps
    noisy = parse("EXIT the office!!! um, so turn LEFT... then just follow the coridor all the way "
                  "until the end; turn rigth & enter the 2nd doorway on your left-hand side please").steps
    assert [(type(a), getattr(a, "side", None), getattr(a, "ordinal", None)) for a in plain] == \
           [(type(b), getattr(b, "side", None), getattr(b, "ordinal", None)) for b in noisy]


def test_landmarks_are_not_turns():
    """'pass the photo on your left' describes the photo; only 'turn right' is a turn."""
    steps = parse("Exit and go left. Walk past the photo on your left and the sofa on your right, "
                  "then turn right into Office-4.").steps
    assert [type(s) for s in steps] == [Exit, Enter]
    # ... though the photo and the sofa place the door (see test_doors_placed_by_a_landmark)
    assert steps[1] == Enter("right", None, PlaceRef("office", "4"), steps[1].text, landmark=True)


def test_right_as_in_just():
    (step,) = parse("enter the first door on the left, right past the clock").steps
    assert (step.side, step.ordinal) == ("left", 1)


def test_remarks_after_the_destination_are_ignored():
    steps = parse("Exit left and enter the next door on the right. If you pass the shoes you have "
                  "gone too far. Office 9 has a printer in the right corner.").steps
    assert [type(s) for s in steps] == [Exit, Enter]


def test_empty_and_wordless_input_are_errors():
    with pytest.raises(BehavenavError, match="empty"):
        parse("   ")
    with pytest.raises(BehavenavError, match="no directions"):
        parse("the quick brown fox")


def test_the_parser_is_lalr_and_compiled_once():
    assert parser() is parser()
    assert parser().options.parser == "lalr"
    tree = parse_tree("exit the office and take a left")
    assert tree.data == "start"


def test_doors_placed_by_a_landmark():
    """'after passing the printer, the next door' is counted from the printer, which the graph does
    not know: the door is marked as placed by a landmark, with no count from here."""
    (step,) = parse("After passing the printer on your left, enter the next door on your right.").steps
    assert (step.side, step.ordinal, step.landmark) == ("right", None, True)
    steps = parse("Walk down the corridor until you pass a window on your left. "
                  "Enter through the next door on your left.").steps
    assert [(type(s), s.side, s.ordinal, s.landmark) for s in steps] == [(Enter, "left", None, True)]
    (step,) = parse("exit to the left, door is on the left between the clock and table").steps[1:]
    assert (step.side, step.landmark) == ("left", True)


def test_a_count_or_a_confirming_landmark_still_counts_from_here():
    (step,) = parse("Enter the second door on your left after you pass the dustbin.").steps
    assert (step.ordinal, step.landmark) == (2, False)
    (step,) = parse("enter the next door on the right, just past a sink").steps
    assert (step.ordinal, step.landmark) == (1, False)
    (step,) = parse("go into the door on the left").steps
    assert step.landmark is False


def test_with_describes_only_its_own_clause():
    """'the corner with the table and fridge' describes the corner; the next clause still counts."""
    steps = parse("Take a sharp left at the corner with the table and fridge and enter Office-1.").steps
    assert [type(s) for s in steps] == [Turn, Enter]
    assert steps[1].place == PlaceRef("office", "1")


def test_a_place_reached_after_a_landmark_is_the_destination():
    for text in ("Turn left after book shelf to Office-10 before Hall-O.",
                 "walk past Room-4 until reaching Office-1, which is on the right side"):
        assert parse(text).destination().number in ("10", "1"), text
    # ... while a place passed is a landmark
    assert parse("walk past Room-4 and turn left").destination() is None


@pytest.mark.parametrize("text, number", [
    ("After turning this corner, take the second door on your left, and you will have reached Office-15.", "15"),
    ("Once you pass the printer on your left office 10 is the first right.", "10"),
    ("After you pass the bed take the door on the right to enter Room-5 directly across from Office-8.", "5"),
    ("Then make a left into Room-0 which is the room right after you see the computer on your left.", "0"),
])
def test_the_named_destination_among_landmarks(text, number):
    """'you have reached X' is no remark; a place just before 'is' is its subject; a place across
    from which the door lies is a landmark; a name beats a kind said after it."""
    assert parse(text).destination().number == number


def test_beside_a_landmark_is_not_just_a_side():
    (step,) = parse("Enter the door to the right of the bed.").steps
    assert (step.side, step.beside) == ("right", True)
    for text in ("the kitchen is on the left side of the hallway", "Go to the room just to the left of yours."):
        (step,) = parse(text).steps
        assert step.side == "left" and not step.beside, text


def test_ordinals_without_a_door_word_and_misspelt():
    (step,) = parse("The room is the third on the right down that hallway.").steps
    assert (step.side, step.ordinal) == ("right", 3)
    (step,) = parse("exit to the right, forth door on the left around the corner").steps[1:]
    assert (step.side, step.ordinal) == ("left", 4)
    # ... but an ordinal of a landmark is no count of doors
    (step,) = parse("pass another sofa on the left and turn right").steps
    assert (type(step), step.side, step.ordinal) == (Turn, "right", None)


@pytest.mark.parametrize("text, step", [
    ("Turn left into the intersection.", Turn("left", text="Turn left into the intersection")),
    ("After passing the sofa on the left, veer left across the room.",
     Turn("left", "hall", text="veer left across the room")),
    ("the Kitchen is going to be the last door on your right.",
     Enter("right", LAST, PlaceRef("kitchen"), "Kitchen is going to be the last door on your right")),
])
def test_into_a_junction_across_a_room_going_to_be(text, step):
    """'into the intersection' is no door; 'across the room' (no number) is the hall; 'is going to
    be' is one 'is'."""
    assert parse(text).steps == (step,)


@pytest.mark.parametrize("text", ["Leave the bathroom and go into the door right across the hall.",
                                  "Go out Office-4 and enter the room right across the hall."])
def test_right_across_is_just_across(text):
    assert parse(text).steps[-1].side == "across"
    # ... "on the right across from the sofa" keeps its side
    assert parse("enter the door on the right across from the sofa").steps[0].side == "right"


def test_a_bare_to_the_right_after_leaving_is_the_way_out():
    steps = parse("Out the door and to the right then enter the first door to your left.").steps
    assert [(type(s), s.side) for s in steps] == [(Exit, "right"), (Enter, "left")]
    # ... while a side with no verb after a landmark describes the landmark
    assert [type(s) for s in parse("exit left, pass the clock to your right, enter the first door").steps] == \
        [Exit, Enter]


@pytest.mark.parametrize("text, side, ordinal", [
    ("Your destination is 4 doors down on the left hand side.", "left", 4),
    ("Take a right. It will be the 3rd door down on the right, directly after the sink.", "right", 3),
    ("3 doors down on your left is office-18", "left", 3),
])
def test_doors_down(text, side, ordinal):
    """'N doors down on the left' is the N-th door on the left; 'down' there starts no new step."""
    step = parse(text).steps[-1]
    assert (type(step), step.side, step.ordinal) == (Enter, side, ordinal)
