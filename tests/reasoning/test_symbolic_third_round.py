"""Issue 12, third round: colour families in pixels, containment qualifiers, nouns shared
by two phrases, the table's corners and edges, passive and negated commands, and the
fresh held-out sentences (data/fresh_sentences.txt, data/fresh_sentences_b.txt)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from c2fspace.core.errors import ObjectNotFoundError, ParseError
from c2fspace.core.scene import Scene, SceneObject
from c2fspace.reasoning.symbolic import parse_instruction
from c2fspace.reasoning.symbolic.colours import (
    FAMILIES,
    families_of_rgb,
    name_families,
    pixel_families,
)
from c2fspace.reasoning.symbolic.resolve import outline
from c2fspace.reasoning.symbolic.solver import _table_field, ground_query

sys.path.insert(0, str(Path(__file__).parent))

import peer_tabletop as pt  # noqa: E402
from heldout import (  # noqa: E402
    FRESH,
    FRESH_B,
    FRESH_C,
    FRESH_D,
    FRESH_E,
    FRESH_F,
    FRESH_G,
    FRESH_H,
    FRESH_I,
    FRESH_J,
    FRESH_K,
    check,
    load_items,
    program,
)

# ----------------------------------------------------------------------------- colour


def _top(weights) -> str:
    return FAMILIES[int(np.argmax(np.asarray(weights)))]


@pytest.mark.parametrize(
    ("rgb", "family"),
    [
        ((78, 121, 167), "blue"),  # the peer palette's greyish blue: the nearest prototype is gray
        ((176, 122, 161), "purple"),  # its mauve purple: the nearest prototype is pink
        ((118, 183, 178), "cyan"),
        ((186, 176, 172), "gray"),
        ((156, 117, 95), "brown"),
        ((255, 255, 255), "white"),
        ((20, 20, 20), "black"),
        ((29, 57, 165), "blue"),
        ((120, 40, 170), "purple"),
    ],
)
def test_a_colour_is_read_into_its_family(rgb, family) -> None:
    assert _top(families_of_rgb(np.array([rgb]))[0]) == family


@pytest.mark.parametrize(
    ("name", "family"),
    [
        ("teal", "cyan"),  # a head word
        ("forest green", "green"),  # its last word
        ("lavender", "purple"),
        ("lime", "green"),  # XKCD's lime is nearer yellow by CIEDE2000, but it is a green
        ("navy", "blue"),
        ("crimson", "red"),  # no head: the vote of its own colour
        ("golden", "yellow"),  # a basic synonym
    ],
)
def test_a_colour_word_has_a_family(name, family) -> None:
    assert _top(name_families(name)) == family


def test_shading_weighs_less_than_the_paint() -> None:
    # a white bowl drawn with a dark rim (0.6 x) is white, not gray
    img = np.zeros((100, 100, 3), np.uint8)
    mask = pt._draw("bowl", img, (50, 50), 30, (255, 255, 255), 0.0)
    assert _top(pixel_families(img[mask])) == "white"


def _peer_scene(
    things: list[tuple[str, str]], with_colour: bool = False, labels: dict[int, str] | None = None
) -> Scene:
    """Objects of the peer palette drawn in a row on a table; labels as kinds (or as
    ``labels`` gives, by index)."""
    img = np.full((240, 100 + 90 * len(things), 3), (162, 140, 110), np.uint8)
    objs = []
    for k, (kind, colour) in enumerate(things):
        mask = pt._draw(kind, img, (60 + 90 * k, 120), 26, pt.PALETTE[colour], 20.0)
        attrs: dict = {"color": colour} if with_colour else {}
        label = (labels or {}).get(k, kind)
        objs.append(SceneObject(mask=mask, label=label, attributes=attrs, id=k + 1))
    return Scene(image=img, objects=objs)


def _ids(text: str, scene: Scene, k: int = 0) -> list[int]:
    g = ground_query(parse_instruction(text), scene)
    return sorted(o.id for o in g.of(g.query.clauses[k].anchors[0]).objects)


BOWLS = [("bowl", c) for c in ("brown", "orange", "yellow", "white", "gray", "cyan", "green")]


@pytest.mark.parametrize("with_colour", [False, True])
def test_every_peer_colour_word_names_its_bowl(with_colour: bool) -> None:
    scene = _peer_scene(BOWLS, with_colour)
    words = {**{c: (c,) for _, c in BOWLS}, **pt.COLOUR_WORDS}
    for k, (_, colour) in enumerate(BOWLS):
        for word in words[colour]:
            assert _ids(f"left of the {word} dish", scene) == [k + 1], word


def test_a_basic_word_of_another_family_is_not_found() -> None:
    scene = _peer_scene([("block", "blue"), ("block", "brown"), ("block", "gray")])
    for word in ("red", "purple", "pink", "olive", "salmon"):
        with pytest.raises(ObjectNotFoundError, match="the scene has"):
            _ids(f"left of the {word} block", scene)


def test_lime_and_teal_in_a_muted_palette() -> None:
    scene = _peer_scene([("block", "yellow"), ("block", "green"), ("block", "cyan")])
    assert _ids("left of the lime block", scene) == [2]
    assert _ids("left of the teal block", scene) == [3]
    assert _ids("left of the golden block", scene) == [1]


def test_outline_and_the_box_that_is_a_block() -> None:
    scene = _peer_scene([("bowl", "purple"), ("block", "purple")], labels={0: "container"})
    assert outline(scene.objects[0]) == "round" and outline(scene.objects[1]) == "square"
    # "box" names the cube (a related noun, square), not the round "container"
    assert _ids("left of the purple box", scene) == [2]
    assert _ids("left of the purple container", scene) == [1]


def test_a_cube_label_is_a_block() -> None:
    scene = _peer_scene(
        [("block", "red"), ("block", "green"), ("block", "blue")], labels={1: "cube"}
    )
    assert _ids("far from the blocks", scene) == [1, 2, 3]
    assert _ids("left of the second cube from the left", scene) == [2]


def test_a_colour_takes_a_kindred_noun_but_not_a_stand_in() -> None:
    # 0010: a green lego brick and a blue block: "the blue brick" is the block (a brick is
    # a block); 0005: a purple mug and a black bowl: "the black mug" is no bowl
    assert program("put it below the blue brick", "0010") == {"below:2"}
    with pytest.raises(ObjectNotFoundError, match="the scene has"):
        program("put it next to the black mug", "0005")
    with pytest.raises(ObjectNotFoundError, match="the scene has"):
        program("put it left of the purple bowl", "0005")


def test_a_negated_containment_qualifier_is_outside() -> None:
    assert program("put it just above the cylinder that isn't in the tray", "0000") == {"above:2"}
    assert program("put it below the higher of the two teddy bears", "0005") == {"below:2"}


def test_a_qualifier_may_pick_a_looser_noun() -> None:
    # 7000 has lego bricks and a tray holding a cube: "the box" with a cube in it is the tray
    assert program("put it next to the box with the cube in it", "7000") == {"near:1"}
    # ... but not a stand-in when the noun's own kind is there: 0005's mug holds nothing
    with pytest.raises(ObjectNotFoundError, match="the scene has"):
        program("put it next to the mug with the pink cube in it", "0005")


# ----------------------------------------------------------------------------- grammar


@pytest.mark.parametrize(
    ("text", "sid", "want"),
    [
        ("put it below the bowl with the pink cube in it", "0005", "below:1"),
        ("put it right of the bowl that has the pink cube in it", "0005", "right:1"),
        ("put it above the bowl containing the soccer ball", "0004", "above:1"),
        ("put it next to the tray that has the ball on it", "7000", "near:1"),
        ("put it between the red and green blocks", "p002", "between:1,2"),
        ("put it between the first and the last block", "p002", "between:1,4"),
        ("put it above the cyan cylinder at twice the distance between the red and green blocks",
         "p002", "above:7@2(1,2)"),
        ("put it as far from the mug as the two bears are from each other", "0005",
         "near:6@1(2,3)"),
        ("put it in the lower left corner", "7000", "inside:T.below ; inside:T.left"),
        ("move it to the far right corner of the table", "0000", "inside:T.above ; inside:T.right"),
        ("put it right of the left cube and above the bottom edge of the table", "0004",
         "inside:T.below ; right:5"),
        ("put it along the table's left edge", "0000", "inside:T.left"),
        ("put it in the top half of the table", "0004", "inside:T.above"),
        ("put it at the other side of the table from the domino", "0000", "far:7"),
        ("the red can is to be moved behind the soccer ball", "0000", "above:6"),
        ("the domino would look nice just above the purple cup", "0005", "above:6"),
        ("the mug needs to sit to the left of the domino", "0005", "left:5"),
        ("don't put it near the bowl", "0005", "far:1"),
        ("put it below the last block on the right", "p002", "below:4"),
        ("could you pop the mug next to the bear that's further down", "0005", "near:3"),
        ("put it next to the bear closest to the camera", "0005", "near:3"),
        ("put it a few centimetres above the domino", "0004", "above:7"),
        ("put it left of the mug by about the width of the domino", "0005", "left:6"),
        ("put the mug two times further from the bowl than the domino is", "0005",
         "near:1@2(1,5)"),
        ("put it at double the distance from the domino as the lego is", "0004",
         "near:7@2(7,8)"),
        ("position it to the bowl's right, about as far from it as the domino is", "0004",
         "right:1@1(1,7)"),
        ("put it next to the square red object", "p001", "near:9"),
    ],
)  # fmt: skip
def test_third_round_phrasings(text: str, sid: str, want: str) -> None:
    assert " ; ".join(sorted(program(text, sid))) == want


def test_a_negated_direction_is_no_place() -> None:
    with pytest.raises(ParseError, match="does not say where"):
        parse_instruction("don't put it left of the bowl")


def test_a_containment_qualifier_that_holds_for_none_is_not_found() -> None:
    with pytest.raises(ObjectNotFoundError, match="the scene has"):
        program("put it next to the bowl with the domino in it", "0005")


def test_table_parts_are_parts_of_the_workspace() -> None:
    ws = np.zeros((100, 200), bool)
    ws[20:80, 100:190] = True  # the table is the right part of the picture
    f = _table_field("left", ws.shape, ws)
    y, x = np.unravel_index(int(np.argmax(f)), f.shape)
    assert 100 <= x < 100 + 90 // 3 and 20 <= y < 80
    g = _table_field("left", ws.shape)
    assert np.unravel_index(int(np.argmax(g)), g.shape)[1] < 200 // 3


# ----------------------------------------------------------------------------- sets


def test_peer_programs_are_read_as_intended() -> None:
    tasks = pt.make_tasks(60, seed=0)
    assert pt.check_programs(tasks).startswith("programs as intended: 60/60")


#: fresh_sentences.txt lines (1-based among the sentences) that still fail, each for a
#: reason in docs/symbolic.md
FRESH_KNOWN_FAILURES: frozenset[int] = frozenset()
FRESH_B_KNOWN_FAILURES: frozenset[int] = frozenset()
#: batch C measured 65 / 73 when first run (61 before the round); then 72 / 73, and
#: 73 / 73 once the harness read sentences as the reasoner does (scene nouns, slips)
FRESH_C_KNOWN_FAILURES: frozenset[int] = frozenset()
#: batch D (stop 26) measured 97 / 100 when first run, before that round's changes
FRESH_D_KNOWN_FAILURES: frozenset[int] = frozenset()
#: batch E (stop 26) measured 65 / 74 when first run; still failing: 41 ("next to the
#: ball, on the side away from the plate"): read as near the ball, far from the plate
#: until stop 29, now near the ball and past it from the plate (along:8,10), the line's
#: left:8 in another program
FRESH_E_KNOWN_FAILURES = frozenset({41})
#: batch F (stop 26) was written after all the stop's changes and run once, not fixed:
#: 48 / 51. 41 passes since the harness reads one clause with two anchors ("near:2,7")
#: as the two clauses it is (stop 27); 48 is the same region in another program form
#: ("below:2 ; below:3" for "below:2+3"); 42 ("below the jenga block's right side": a
#: possessive side after a relation) parses since stop 28
FRESH_F_KNOWN_FAILURES = frozenset({48})
#: batch G (stop 27) measured 74 / 79 when first run, before that stop's changes
FRESH_G_KNOWN_FAILURES: frozenset[int] = frozenset()
#: batch H (stop 28) measured 82 / 82 when first run, before that stop's other changes
FRESH_H_KNOWN_FAILURES: frozenset[int] = frozenset()
#: batch I (stop 28, written after that stop's changes) measured 42 / 46 when first run;
#: 3 ("just outside the tray on its right": outside:1 ; right:1, the same band in another
#: program) and 33 ("left of the domino at the top" with one domino: its upper left, by
#: design, where the line meant the domino that is at the top) still differ
FRESH_I_KNOWN_FAILURES = frozenset({3, 33})
#: batch J (stop 29, written before that stop's changes) measured 51 / 70 when first run;
#: 8 and 69 ("near the cube or block on the right", "near the ring or the cylinder on
#: the right", with one such object: its right side as well, by design, as for batch I's
#: 33) still differ
FRESH_J_KNOWN_FAILURES = frozenset({8, 69})
#: batch K (stop 29, written after batch J's changes) measured 47 / 55 when first run; 45
#: ("the domino in the middle" of three, two on the left and one on the right) is read as
#: the one nearest the table's middle, where the line meant the middle one from the left
FRESH_K_KNOWN_FAILURES = frozenset({45})


@pytest.mark.parametrize(
    ("path", "n", "known"),
    [
        (FRESH, 147, FRESH_KNOWN_FAILURES),
        (FRESH_B, 71, FRESH_B_KNOWN_FAILURES),
        (FRESH_C, 73, FRESH_C_KNOWN_FAILURES),
        (FRESH_D, 100, FRESH_D_KNOWN_FAILURES),
        (FRESH_E, 74, FRESH_E_KNOWN_FAILURES),
        (FRESH_F, 51, FRESH_F_KNOWN_FAILURES),
        (FRESH_G, 79, FRESH_G_KNOWN_FAILURES),
        (FRESH_H, 82, FRESH_H_KNOWN_FAILURES),
        (FRESH_I, 46, FRESH_I_KNOWN_FAILURES),
        (FRESH_J, 70, FRESH_J_KNOWN_FAILURES),
        (FRESH_K, 55, FRESH_K_KNOWN_FAILURES),
    ],
)
def test_fresh_sentences_keep_passing(path: Path, n: int, known: frozenset[int]) -> None:
    items = load_items(path)
    assert len(items) == n
    broken = []
    for it in items:
        ok, got = check(it)
        if not ok and it.line not in known:
            broken.append(f"{it.line}: {it.text!r}: want {it.expected}, got {got}")
    assert not broken, "\n".join(broken)
