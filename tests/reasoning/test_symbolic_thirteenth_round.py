"""Issue 12, stop 31: the misses of batches N, O and P (data/fresh_sentences_n.txt, 50 / 70
when first run, data/fresh_sentences_o.txt, 48 / 70, and data/fresh_sentences_p.txt,
38 / 70, all written by authors who had not read the parser): remarks after a comma ("so I can reach it", "no rush", "ta"),
hesitations and words said twice ("er, ...", "uh ... the the mug"), a sentence's end as a
clause boundary, terse commands with no verb ("mug, left of upper bear", "cyl: above
lego"), a learner's wording ("at left side from", "near from", "more down from"), shade
words before a colour ("ash-grey"), a container word for a bowl, lightness words read
from the pixels ("the pale bowl"), "with A below it and B above it", and a qualifier
after the first clause's anchor when the object to move is one of a kind; from P, an
object said by its use or its parts ("the container you drink from", "the thing with a
beak"), "whatever is closest to X", a pick by rank of distance ("the ball that's second
nearest the duck"), "the object in the tray nearest the duck" (the pick is the object's
when there is one tray), "the block between the green one and the yellow one", elderly
politeness and held letters ("pleeease"), and jargon ("proximal to", "distal to"); from Q
(44 / 70) and R (52 / 60, on the household scenes h001-h003), the free-space questions of
point and region benchmarks ("Locate some free space left of the bowl"), route-like
directions ("go to the plate, then move a bit to its right"), and household labels
("the green apple", "the bottle", "the soda", "the electronics", "the notepad").

The cases are variants of the batches' lines (other objects, other wording), so the
batches keep measuring."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from heldout import program  # noqa: E402

from c2fspace.core.errors import C2FSpaceError, ParseError  # noqa: E402
from c2fspace.reasoning.symbolic.lexicon import tokenize  # noqa: E402
from c2fspace.reasoning.symbolic.parser import parse_instruction  # noqa: E402

# Scenes (tests/reasoning/data): 0000 tray 1, red cylinder 2, blue 3 and green 4 (in the
# tray), plate 5, ball 6, domino 7, jenga block 8; 0005 bowl 1, bears 2 (upper) and 3,
# block 4, domino 5, mug 6; 0010 tray 1, blue block 2, red block 3 (in the tray), dominoes
# 4 (lower) and 5, red cylinder 6, lego 7, duck 8, mug 9; 7000 tray 1, lego bricks 2 and 3, block 4,
# domino 5, cylinder 6, jenga block 7, ball 8, duck 9, plate 10; p001 brown bowl 1, orange
# container 2, teal block 3, blue cube 4, purple ring 5, green cylinder 6, gray disk 7,
# yellow ring 8, red block 9; p002 red 1, green 2, blue cube 3, yellow 4 blocks, pink bowl 5,
# white bowl 6, cyan cylinder 7, brown ring 8.


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0000", "put the ball left of the plate, so the arm can reach it", {"left:5"}),
        ("0000", "put the ball left of the plate, no hurry", {"left:5"}),
        ("0000", "put the ball next to the domino? cheers mate", {"near:7"}),
        ("0000", "put the domino above the plate. not sure it fits", {"above:5"}),
        ("0000", "erm, could you put the ball below the tray", {"below:1"}),
        ("0000", "umm put the ball uh next to the the plate", {"near:5"}),
        ("0000", "ok so put it to the to the left of the domino", {"left:7"}),
        ("0000", "put it comma right of the plate period", {"right:5"}),
        ("0000", "I'd really like the ball kinda close to the plate", {"near:5"}),
        ("0000", "I think the ball would look better left of the domino", {"left:7"}),
    ],
)
def test_remarks_hesitations_and_repeats_are_skipped(
    scene_id: str, text: str, want: set[str]
) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    "text",
    [
        "put it left of the mug zorp",  # an unknown word right after the place
        "put the spoon to the left of the mug and wobble it",
        "thanks, that's all for now",
        "what colour is the duck?",
    ],
)
def test_words_that_are_no_remark_still_fail(text: str) -> None:
    with pytest.raises(ParseError):
        parse_instruction(text)


def test_a_remark_is_kept_in_the_notes() -> None:
    q = parse_instruction("put it left of the plate, so I can reach it")
    assert any("so i can reach it" in n for n in q.notes)


def test_the_end_of_a_sentence_is_a_boundary_but_no_token_at_the_end() -> None:
    assert tokenize("left of the mug? ta") == ["left", "of", "the", "mug", ",", "ta"]
    assert tokenize("left of the mug!") == ["left", "of", "the", "mug"]
    assert tokenize("put it down. thanks") == ["put", "it", "down", ",", "thanks"]


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0005", "block, right of lower bear", {"right:3"}),
        ("0005", "block: left of mug", {"left:6"}),
        ("0010", "duck -> right of blue blk", {"right:2"}),
        ("0010", "cyl >> below upper dom", {"below:5"}),
        ("0010", "lego -> E of mug", {"right:9"}),
        ("0000", "goal: near plate", {"near:5"}),
    ],
)
def test_terse_commands(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0000", "put the ball at right side from the plate", {"right:5"}),
        ("0000", "put the ball close from the domino", {"near:7"}),
        ("0000", "i want that you put it more up from the plate", {"above:5"}),
        ("0000", "put it in middle of plate and domino", {"between:5,7"}),
        ("0000", "put it nearer to the back edge than the plate", {"above:5"}),
        ("0000", "move the ball towards the robot from the domino", {"below:7"}),
        ("0000", "put it away from me, just past the plate", {"above:5"}),
        ("0005", "put the block two finger widths from the mug", {"near:6"}),
        ("0005", "put the block an inch from the mug", {"near:6"}),
        ("0005", "get the block as far as you possibly can from the mug", {"far:6"}),
        ("0000", "put it in the opposite corner from the plate", {"far:5"}),
        (
            "0000",
            "put the domino in the right back corner of the table",
            {"inside:T.right", "inside:T.above"},
        ),
        ("0000", "put it in the free top right corner", {"inside:T.right", "inside:T.above"}),
        ("0000", "put it on the emptier half of the table", {"far:*"}),
        ("0010", "put the duck the same distance from the mug as the lego is", {"near:9@1(7,9)"}),
    ],
)
def test_learner_wording_lengths_and_table_parts(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("p001", "put it above the ash-grey disk", {"above:7"}),
        ("p001", "put it left of the pewter grey coin", {"left:7"}),
        ("p002", "put it right of the salmon bin", {"right:5"}),
        ("p002", "put it below the pale bowl", {"below:6"}),
        ("p002", "put it above the dark bowl", {"above:5"}),
        ("p001", "put it left of the crimson diamond", {"left:9"}),
        ("7000", "put it left of the bath toy", {"left:9"}),
    ],
)
def test_shades_containers_lightness_and_kinds(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


def test_a_cup_is_not_a_bowl_or_a_cylinder() -> None:
    # 0004 has a bowl and no mug; 0000 a blue cylinder and no cup: both authors of the
    # batches read these as absent objects (the scene has no cup), and so does the resolver
    with pytest.raises(C2FSpaceError):
        program("put it in front of the coffee mug", "0004")
    with pytest.raises(C2FSpaceError):
        program("put it left of the blue cup", "0000")


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        (
            "p001",
            "put it left of the purple ring, with the red block below it and the brown bowl above it",
            {"left:5", "above:9", "below:1"},
        ),
        (
            "p001",
            "put it between the rings, with it also below the brown bowl",
            {"between:5+8", "below:1"},
        ),
        # two blocks in 0010, one of them left of the red cylinder: that one
        ("0010", "put the duck above the block left of the red cylinder", {"above:2"}),
        # ... and "the ball is on the right" after the place says where the ball is
        ("7000", "put the plate below the duck, the duck is on the left", {"below:9"}),
    ],
)
def test_inverse_chains_and_qualified_anchors(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0010", "put it left of the thing you drink out of", {"left:9"}),
        ("7000", "put it above the one you eat from", {"above:10"}),
        ("7001", "put it below the toy with a beak", {"below:6"}),
        ("0010", "put the duck right of whatever is nearest to the mug", {"right:7"}),
        ("7001", "put it left of the ball that is third nearest the duck", {"left:4"}),
        ("7000", "put it next to the object in the tray closest to the plate", {"near:8"}),
        ("0000", "put it left of the cylinder in the tray nearest the plate", {"left:4"}),
        # p002's blocks lie in a row: red 1, green 2, the blue cube 3, yellow 4
        ("p002", "put it below the thing between the green block and the yellow one", {"below:3"}),
        ("p002", "put it below the block between the red one and the cube", {"below:2"}),
        # 0005: the upper bear lies on the way from the bowl to the mug
        ("0005", "put it next to the thing that's between the bowl and the mug", {"near:2"}),
        ("0000", "would you be so good as to put it a wee bit left of the plate", {"left:5"}),
        ("0000", "put it by the domino pleeease", {"near:7"}),
        ("0000", "place the sample proximal to the plate", {"near:5"}),
        ("0000", "place it distal to the tray", {"far:1"}),
        ("0000", "put it anywhere, as long as it's outside the tray", {"outside:1"}),
        ("0000", "put it somewhere that isn't near the plate", {"far:5"}),
        ("0000", "put it above the plate instead of below it", {"above:5"}),
        ("0004", "put it in the big red pail", {"inside:1"}),
    ],
)
def test_uses_parts_ranks_and_picks_between(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        ("0000", "Identify some open space to the right of the plate", {"right:5"}),
        ("0000", "Point at a free spot between the plate and the domino", {"between:5,7"}),
        ("0000", "Find an empty area behind the tray that is free of clutter", {"above:1"}),
        ("0000", "Mark a spot left of the domino where an object could go", {"left:7"}),
        ("0000", "could you find a spot for the ball close to the plate?", {"near:5"}),
        ("0000", "go to the plate, then move a bit to its right", {"right:5"}),
        ("0000", "walk from the plate to the domino and stop halfway", {"between:5,7"}),
        ("0000", "start at the domino and keep going toward the plate", {"along:5,7"}),
        ("0000", "put it right of the cylinder that is further to the left", {"right:2"}),
        ("0000", "put it below the ball nearest the left cylinder", {"below:6"}),
    ],
)
def test_free_space_questions_and_routes(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # h001: basket 1, red apple 2, green apple 3 (in the basket), banana 4, orange 5,
        # cutting board 6, knife 7, fork 8, spoon 9, coffee mug 10; h002: tray 1, laptop 2,
        # mouse 3, pens 4-6, stapler 7, notebook 8, smartphone 9 (in the tray), mug 10;
        # h003: box 1, remote 2, plant 3, books 4 and 5, soda cans 6 (red) and 7, water
        # bottle 8, toy car 9, rubik's cube 10
        ("h001", "put it between the red apple and the spoon", {"between:2,9"}),
        ("h001", "pack it into the basket", {"inside:1"}),
        ("h003", "put it left of the red soda", {"left:6"}),
        ("h003", "put it behind the bottle", {"above:8"}),
        ("h002", "put it far from the electronics", {"far:2+3+9"}),
        ("h002", "put it next to the notepad", {"near:8"}),
        ("h002", "put it left of the things you write with", {"left:4+5+6"}),
        # "coffee" is an XKCD colour, but with nothing after it, the first word of a label
        ("h001", "put it near the coffee", {"near:10"}),
    ],
)
def test_household_labels(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


@pytest.mark.parametrize(
    ("scene_id", "text", "want"),
    [
        # batch S (71 / 80 first run): typed slips, verbs and a "one" of the moved kind
        ("0000", "id like the ball nearer to the plate", {"near:5"}),
        ("0000", "put the ball in front of the plate, not to far from it", {"below:5", "near:5"}),
        (
            "0000",
            "put it below the plate but don't let it get close to the domino",
            {"below:5", "far:7"},
        ),
        ("0000", "could you wedge the ball between the plate and the domino", {"between:5,7"}),
        ("0000", "lay the domino flat next to the plate", {"near:5"}),
        ("0000", "put it right of the flat plate", {"right:5"}),  # an adjective there
        ("h002", "put the blue biro between the red one and the black one", {"between:5,6"}),
        ("0004", "put it right of the domino that's off on its own", {"right:7"}),
    ],
)
def test_typed_slips_verbs_and_one_of_the_kind(scene_id: str, text: str, want: set[str]) -> None:
    assert program(text, scene_id) == want


def test_the_first_clause_may_say_which_object_moves() -> None:
    # h001 has two apples, the green one (3) in the basket: "in the basket" says which
    # apple moves when "in the basket beside the orange" cannot hold (the orange is far)
    from heldout import scene

    from c2fspace.reasoning.symbolic.backend import read_in_scene

    text = "put the apple that is inside the basket next to the orange"
    assert program(text, "h001") == {"near:5"}
    g, _ = read_in_scene(text, scene("h001"))
    assert g.target is not None and g.target.id == 3
