"""The symbolic parser on hand-written instructions (not the benchmark generator's templates).

Each case is an instruction and the expected query in a compact form:
``target: relation(anchor, ...)@factor x(a, b) & ...``, where an anchor is
``colour_noun`` with ``[selector]`` (``[left2]`` = second from the left,
``[closest:duck]``), ``{qualifier:anchor}`` and ``*`` for a plural phrase.
"""

from __future__ import annotations

import pytest

from c2fspace.core.errors import ParseError
from c2fspace.reasoning.symbolic import Query, Reference, parse_instruction
from c2fspace.reasoning.symbolic.lexicon import tokenize


def _ref(r: Reference) -> str:
    s = r.noun.replace(" ", "_")
    if r.color:
        s = f"{r.color}_{s}"
    if r.plural:
        s += "*"
    for a in r.attributes:
        s = f"{a}_{s}"
    for sel in r.selectors:
        rank = "" if sel.rank == 1 else str(sel.rank)
        anchor = f":{_ref(sel.anchor)}" if sel.anchor else ""
        s += f"[{sel.key}{rank}{anchor}]"
    for q in r.qualifiers:
        s += f"{{{q.relation}:{_ref(q.anchor)}}}"
    return s


def summary(q: Query) -> str:
    parts = []
    for c in q.clauses:
        s = f"{c.relation}({','.join(_ref(a) for a in c.anchors)})"
        if c.distance:
            a, b = c.distance.between
            s += f"@{c.distance.factor:g}x({_ref(a)},{_ref(b)})"
        parts.append(s)
    target = _ref(q.target) if q.target else "-"
    return f"{target}: " + " & ".join(parts)


CASES = [
    ("Next to the bowl", "-: near(bowl)"),
    ("Next, put it left of the mug", "-: left(mug)"),
    ("Close to the plate, not on it and left of the cup.", "-: outside(plate) & left(mug)"),
    ("place it a little further left than the box", "-: left(box)"),
    ("Place the mug near the top right corner of the table", "mug: above(table) & right(table)"),
    ("place the ball so it's touching the plate", "soccer_ball: near(plate)"),
    ("I want the ball between the tray and the box, please", "soccer_ball: between(tray,box)"),
    ("place it below and to the left of the mug", "-: left(mug) & below(mug)"),
    ("put it above and right of the cup", "-: right(mug) & above(mug)"),
    ("I'd like the banana placed to the right of the bowl.", "banana: right(bowl)"),
    ("put the cup on the table next to the bowl", "mug: near(bowl)"),
    ("Position the spoon to the immediate right of the bowl", "spoon: right(bowl)"),
    ("Place the block on the far side of the tray from the duck", "block: along(tray,duck)"),
    ("Put the block on the upper left of the plate", "block: above(plate) & left(plate)"),
    ("Put it north-west of the duck", "-: above(duck) & left(duck)"),
    ("put it across the tray from the duck", "-: along(tray,duck)"),
    ("put it below the red mug and to its right", "-: below(red_mug) & right(red_mug)"),
    ("put the fork just past the cupcake, coming from the plate", "fork: along(cupcake,plate)"),
    ("leave it beyond the bowl on the line from the red mug", "-: along(bowl,red_mug)"),
    (
        "place the spoon continuing from the tray through the mug, twice the distance between the two blocks beyond the mug",
        "spoon: along(mug,tray)@2x(block*,block*)",
    ),
    ("put it on the right of the duck nearest the top edge of the table", "-: right(duck[top])"),
    ("Set it left of the cube that is yellow", "-: left(yellow_block)"),
    ("set the pear next to the basket but not inside it", "pear: outside(tray)"),
    ("Put the pen over the knife", "pen: above(knife)"),
    ("put it on the inside of the bowl", "-: inside(bowl)"),
    (
        "place it below the plate, the same distance as between the fork and the knife away",
        "-: below(plate)@1x(fork,knife)",
    ),
    (
        "Put the teddy right of the mug closest to the left side of the image",
        "teddy_bear: right(mug[left])",
    ),
    (
        "Place the spoon to the right of the cupcake at twice the distance between the cup and the pizza.",
        "spoon: right(cupcake)@2x(mug,pizza)",
    ),
    ("Put it left of the red mug", "-: left(red_mug)"),
    ("Could you move the duck next to the second block from the left?", "duck: near(block[left2])"),
    ("Drop the ball into the tray, please", "soccer_ball: inside(tray)"),
    ("Set the fork down between the plate and the bowl", "fork: between(plate,bowl)"),
    ("Slide the box in the direction of the mug from the plate", "box: along(mug,plate)"),
    (
        "Push it along the direction from the plate to the mug by half the distance between the duck and the box",
        "-: along(mug,plate)@0.5x(duck,box)",
    ),
    ("Keep the cup far away from the teddy bear", "mug: far(teddy_bear)"),
    ("Put the soccer ball outside of the tray", "soccer_ball: outside(tray)"),
    ("Place it above the leftmost block and near the duck", "-: above(block[left]) & near(duck)"),
    (
        "I want you to put the mug to the left of the block closest to the duck",
        "mug: left(block[closest:duck])",
    ),
    ("put it on the plate", "-: inside(plate)"),
    ("place the lego brick below the mug inside the tray", "lego_brick: below(mug{inside:tray})"),
    ("Somewhere to the left of the green cylinder", "-: left(green_cylinder)"),
    ("Move the mug in the tray to the left of the plate", "mug{inside:tray}: left(plate)"),
    ("put the domino between the two mugs", "domino: between(mug*)"),
    (
        "Put the duck 1.5 times the distance between the mug and the bowl to the left of the plate",
        "duck: left(plate)@1.5x(mug,bowl)",
    ),
    ("put it right next to the big box", "-: near(box[largest])"),
    (
        "Place the fork on the left side of the plate, at three times the distance between the apple and the banana.",
        "fork: left(plate)@3x(apple,banana)",
    ),
    (
        "put the block to the left of the mug that is above the plate",
        "block: left(mug{above:plate})",
    ),
    (
        "put it twice as far as the cup is from the plate to the right of the bowl",
        "-: right(bowl)@2x(mug,plate)",
    ),
    ("the space between the duck and the mug", "-: between(duck,mug)"),
    ("Place the red block on the left", "red_block: left(table)"),
    ("Put the apple near the third jenga block from the right", "apple: near(jenga_block[right3])"),
    ("leave the banana away from the bowls", "banana: far(bowl*)"),
    ("put the pen somewhere far from the mug and the duck", "pen: far(mug,duck)"),
    (
        "place the bear in the direction of the bowl as seen from the plate",
        "teddy_bear: along(bowl,plate)",
    ),
    ("rest the pizza on top of the box", "pizza: inside(box)"),
    ("Please take the spoon out of the tray", "spoon: outside(tray)"),
    ("west of the yellow duck", "-: left(yellow_duck)"),
    ("Place the cupcake east of the blue plate", "cupcake: right(blue_plate)"),
    ("Position the mug just above the tray", "mug: above(tray)"),
    ("Stick the domino beneath the rightmost cylinder", "domino: below(cylinder[right])"),
    ("Put the teddy in front of the bowl", "teddy_bear: below(bowl)"),
    ("Put the cube behind the green mug", "block: above(green_mug)"),
    ("the cup goes to the right hand side of the orange box", "mug: right(orange_box)"),
    ("place the jenga block adjacent to the pink domino", "jenga_block: near(pink_domino)"),
    ("put it close to the smallest block", "-: near(block[smallest])"),
    ("place the soccer ball on the right of the lowest mug", "soccer_ball: right(mug[bottom])"),
    ("Set the plate north of the football", "plate: above(soccer_ball)"),
    ("Move it below the topmost lego brick", "-: below(lego_brick[top])"),
    ("Put the mug beside the duck that is inside the tray", "mug: near(duck{inside:tray})"),
    ("place the bowl to the right of the second mug from the top", "bowl: right(mug[top2])"),
    ("Put the spoon in the bowl", "spoon: inside(bowl)"),
    ("Put the fork inside the white bowl", "fork: inside(white_bowl)"),
    ("put the banana within the tray", "banana: inside(tray)"),
    ("Place the duck at the bottom of the yellow block", "duck: below(yellow_block)"),
    ("Place the domino far from the brown teddy bear", "domino: far(brown_teddy_bear)"),
    ("Move the block halfway between the duck and the plate", "block: between(duck,plate)"),
    ("Put it in between the red cup and the green cup", "-: between(red_mug,green_mug)"),
    ("place the cylinder in the middle of the tray", "cylinder: inside(tray)"),
    ("place it near the mug nearest the bowl", "-: near(mug[closest:bowl])"),
    (
        "put the box to the right of the cylinder farthest from the tray",
        "box: right(cylinder[farthest:tray])",
    ),
    (
        "Place the toy duck to the left of the lego, and below the bowl",
        "duck: left(lego_brick) & below(bowl)",
    ),
    ("Place the apple beside the plate and above the knife", "apple: near(plate) & above(knife)"),
    (
        "put the pear below the plate by double the distance between the mug and the duck",
        "pear: below(plate)@2x(mug,duck)",
    ),
    (
        "Put the egg to the left of the tray at the distance between the two blocks",
        "egg: left(tray)@1x(block*,block*)",
    ),
    (
        "place it toward the bowl from the mug at twice the distance between the mug and the bowl",
        "-: along(bowl,mug)@2x(mug,bowl)",
    ),
    ("move the cup in the direction from the tray towards the duck", "mug: along(duck,tray)"),
    (
        "put the carrot on the left of the box at half the distance between the duck and the mug",
        "carrot: left(box)@0.5x(duck,mug)",
    ),
    (
        "Put the plate right of the mug by three times the gap between the block and the domino",
        "plate: right(mug)@3x(block,domino)",
    ),
    ("Put the lemon to the south of the orange mug", "lemon: below(orange_mug)"),
    ("place the ball away from the blocks", "soccer_ball: far(block*)"),
    ("Can you put the cup next to the third block?", "mug: near(block[left3])"),
    ("put the bear out of the box", "teddy_bear: outside(box)"),
    ("put it in the centre of the table", "-: inside(table)"),
    ("place it on the right", "-: right(table)"),
    ("Place the duck at the top", "duck: above(table)"),
    ("Place the mug to the left of the middle block", "mug: left(block[middle])"),
    (
        "move the brick at twice the distance between the cup and the duck to the right of the tray",
        "lego_brick: right(tray)@2x(mug,duck)",
    ),
    ("put it to the right of both the mug and the bowl", "-: right(mug,bowl)"),
    ("Place it by the last domino", "-: near(domino[left-1])"),
    (
        "place the fork to the right of the plate and to the left of the cup",
        "fork: right(plate) & left(mug)",
    ),
    (
        "put the spoon to the left of the knife which is to the right of the plate",
        "spoon: left(knife{right:plate})",
    ),
    ("The mug should be placed near the plate", "mug: near(plate)"),
    (
        "put the cupcake to the left-hand side of the big purple bowl",
        "cupcake: left(purple_bowl[largest])",
    ),
    (
        "Put the lego brick right of the blue domino, at 2x the distance between the duck and the ball",
        "lego_brick: right(blue_domino)@2x(duck,soccer_ball)",
    ),
]


@pytest.mark.parametrize(("instruction", "expected"), CASES)
def test_parses_hand_written_instruction(instruction: str, expected: str) -> None:
    assert summary(parse_instruction(instruction)) == expected


def test_has_at_least_sixty_distinct_instructions() -> None:
    assert len({c[0].lower() for c in CASES}) >= 60


@pytest.mark.parametrize(
    "instruction",
    [
        "",
        "   ",
        "put the mug",
        "make me a sandwich",
        "left of",
        "put it between the mug",
        "place it to the left of the mug at twice the distance between the cup",
        "put it at twice the distance between the mug and the duck",
    ],
)
def test_unreadable_instruction_raises_parse_error(instruction: str) -> None:
    with pytest.raises(ParseError):
        parse_instruction(instruction)


def test_parse_error_says_what_was_understood() -> None:
    with pytest.raises(ParseError) as info:
        parse_instruction("put the spoon to the left of the mug and wobble it")
    msg = str(info.value)
    assert "wobble" in msg
    assert "to the left of the mug" in msg
    assert "spoon" in msg


def test_scene_labels_extend_the_nouns() -> None:
    q = parse_instruction("put it left of the stapler", extra_nouns=["stapler"])
    assert summary(q) == "-: left(stapler)"
    # a label whose first word is a listed noun ("desk" = the table) needs the scene's labels
    with pytest.raises(ParseError):
        parse_instruction("put it left of the desk lamp")
    q = parse_instruction("put it left of the desk lamp", extra_nouns=["desk lamp"])
    assert summary(q) == "-: left(desk_lamp)"


# An unlisted head noun in a reference position names an object of that label, so that the
# resolver finds a user's "stapler" or says that the scene has no elephant.
OPEN_NOUN_CASES = [
    ("left of the elephant", "-: left(elephant)"),
    ("put it left of elephant", "-: left(elephant)"),
    ("put it between the elephant and the duck", "-: between(elephant,duck)"),
    ("somewhere between giraffe and stapler", "-: between(giraffe,stapler)"),
    ("in between the elephants", "-: between(elephant*)"),
    ("place the stapler next to the red elephant", "stapler: near(red_elephant)"),
    ("the stapler goes right of the mug", "stapler: right(mug)"),
    ("near the toy elephant, please", "-: near(toy_elephant)"),
    ("right of the big stapler", "-: right(stapler[largest])"),
    ("put it to the right of the coffee machine", "-: right(coffee_machine)"),
    ("left of the second elephant from the right", "-: left(elephant[right2])"),
    ("far from the stapler in the tray", "-: far(stapler{inside:tray})"),
    ("left of the mug and the stapler", "-: left(mug,stapler)"),
    (
        "right of the mug at twice the distance between the elephant and the duck",
        "-: right(mug)@2x(elephant,duck)",
    ),
    ("in the direction of the elephant from the mug", "-: along(elephant,mug)"),
]


@pytest.mark.parametrize(("instruction", "expected"), OPEN_NOUN_CASES)
def test_unlisted_noun_after_a_relation_is_an_object(instruction: str, expected: str) -> None:
    assert summary(parse_instruction(instruction)) == expected


@pytest.mark.parametrize(
    "instruction",
    [
        "the elephant",  # an object but no relation
        "put the elephant",
        "blah blah blah",
        "left of the mug zorp",  # a stray word after a complete reference is no object
        "move the stapler and wobble it",
    ],
)
def test_unlisted_words_without_a_relation_stay_parse_errors(instruction: str) -> None:
    with pytest.raises(ParseError):
        parse_instruction(instruction)


def test_segments_and_phrases() -> None:
    q = parse_instruction(
        "place the spoon to the right of the cupcake at twice the distance between the cup "
        "and the pizza"
    )
    assert q.object_phrases() == ("the spoon", "the cupcake", "the cup", "the pizza")
    (clause,) = q.clauses
    assert clause.text.startswith("to the right of the cupcake")
    assert clause.distance is not None and clause.distance.factor == 2.0


@pytest.mark.parametrize(
    ("text", "tokens"),
    [
        ("Left-most mug!", ["leftmost", "mug"]),
        ("the teddy-bear's left", ["the", "teddy", "bear", "is", "left"]),
        ("at 2x the gap", ["at", "2", "times", "the", "gap"]),
        ("1.5 times, please", ["1.5", "times", ",", "please"]),
    ],
)
def test_tokenize(text: str, tokens: list[str]) -> None:
    assert tokenize(text) == tokens
