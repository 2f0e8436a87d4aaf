"""The symbolic reasoner on the language of issue 12: filler, possessives, picture and
compass directions, diagonals, long chains, distance forms, colour names grounded in
pixels, category nouns, and the robustness set's figures."""

from __future__ import annotations

import numpy as np
import pytest

from c2fspace.core.errors import ObjectNotFoundError, ParseError
from c2fspace.reasoning.symbolic import parse_instruction
from c2fspace.reasoning.symbolic.grounding import ground_query
from c2fspace.reasoning.symbolic.robustness import build_scene, evaluate
from c2fspace.reasoning.symbolic.solver import solve


def rels(text: str) -> list[tuple[str, str]]:
    """(relation, anchor noun) of each clause, sorted (a conjunction has no order)."""
    q = parse_instruction(text)
    return sorted((c.relation, "+".join(a.noun for a in c.anchors)) for c in q.clauses)


CASES = [
    # filler never makes a sentence fail
    ("would it fit to the left of the mug?", [("left", "mug")]),
    ("could you put it near the bowl as seen from above, thanks!", [("near", "bowl")]),
    ("in the photo, place it below the duck", [("below", "duck")]),
    ("put it right of the box if there is room", [("right", "box")]),
    ("hey robot, set it behind the plate for me", [("above", "plate")]),
    # possessives and sides
    ("put it on the mug's left", [("left", "mug")]),
    ("place it at the bowl's right-hand edge", [("right", "bowl")]),
    ("put it on the left side of the box", [("left", "box")]),
    ("set it at the plate's far side", [("above", "plate")]),
    ("put it on the far side of the duck", [("above", "duck")]),
    # compass and picture directions
    ("put it north of the mug", [("above", "mug")]),
    ("put it to the east of the bowl", [("right", "bowl")]),
    ("put it nearer the top edge of the photo than the duck", [("above", "duck")]),
    ("put it lower in the frame than the plate", [("below", "plate")]),
    ("put it underneath the box", [("below", "box")]),
    # diagonals in every order
    ("put it upper-left of the mug", [("above", "mug"), ("left", "mug")]),
    ("put it above and to the right of the mug", [("above", "mug"), ("right", "mug")]),
    ("put it diagonally below-left of the mug", [("below", "mug"), ("left", "mug")]),
    ("put it to the left of and below the mug", [("below", "mug"), ("left", "mug")]),
    ("put it left and above the mug", [("above", "mug"), ("left", "mug")]),
    ("put it south-east of the mug", [("below", "mug"), ("right", "mug")]),
    # far, and the other end of the table
    ("put it as far away as possible from the duck", [("far", "duck")]),
    ("put it at the opposite end of the table from the bowl", [("far", "bowl")]),
    ("move the cup to the other end of the table", [("far", "mug")]),
    ("put it as far away as possible", [("far", "object")]),
    ("put the ball far from everything", [("far", "object")]),
    # openings, follow-ups and lengths people add
    ("pick up the ball and put it left of the tray, please", [("left", "tray")]),
    ("can the ball go right of the can?", [("right", "cylinder")]),
    ("ball -> left of box", [("left", "box")]),
    ("put it right of the box, a little lower", [("below", "box"), ("right", "box")]),
    ("put it close to, but left of, the cup", [("left", "mug"), ("near", "mug")]),
    ("put it 10 cm to the left of the box", [("left", "box")]),
    ("put it at the midpoint of the box and the can", [("between", "box+cylinder")]),
    ("put it in front of the can (from the camera's point of view)", [("below", "cylinder")]),
]


@pytest.mark.parametrize(("text", "expected"), CASES)
def test_phenomena_parse(text: str, expected: list[tuple[str, str]]) -> None:
    assert rels(text) == sorted(expected)


def test_seven_clause_chain_with_every_joiner() -> None:
    text = (
        "put it left of the mug and right of the bowl, above the duck while below the box "
        "but also near the plate and also far from the tray as well as close to the ball"
    )
    assert rels(text) == sorted(
        [
            ("left", "mug"),
            ("right", "bowl"),
            ("above", "duck"),
            ("below", "box"),
            ("near", "plate"),
            ("far", "tray"),
            ("near", "soccer ball"),
        ]
    )


@pytest.mark.parametrize(
    ("text", "factor"),
    [
        ("put it left of the bowl, twice as far from it as the mug is from the duck", 2.0),
        ("put it left of the bowl, half as far away from it as the mug is from the duck", 0.5),
        ("put it left of the bowl keeping the gap between the mug and the duck", 1.0),
        ("put it left of the bowl by three times the distance between the mug and the duck", 3.0),
        ("put it left of the bowl at the same distance as the mug is from the duck", 1.0),
    ],
)
def test_distance_forms(text: str, factor: float) -> None:
    (clause,) = parse_instruction(text).clauses
    assert clause.relation == "left" and clause.distance is not None
    assert clause.distance.factor == pytest.approx(factor)
    assert [r.noun for r in clause.distance.between] == ["mug", "duck"]


@pytest.mark.parametrize(
    "text",
    [
        "put it left of the bowl by -3 times the distance between the mug and the duck",
        "put it left of the bowl at 0 times the distance between the mug and the duck",
    ],
)
def test_negative_or_zero_factor_is_a_parse_error(text: str) -> None:
    with pytest.raises(ParseError, match="positive"):
        parse_instruction(text)


def test_qualifiers_and_selectors() -> None:
    q = parse_instruction("put it left of the cup sitting on the plate")
    (anchor,) = q.clauses[0].anchors
    assert anchor.noun == "mug" and anchor.qualifiers[0].relation == "inside"
    q = parse_instruction("put it near the block nearest the bowl")
    (sel,) = q.clauses[0].anchors[0].selectors
    assert (sel.key, sel.anchor.noun if sel.anchor else None) == ("closest", "bowl")
    q = parse_instruction("put it below the second cube from the right")
    assert q.clauses[0].anchors[0].selectors[0].to_dict() == {"key": "right", "rank": 2}


def test_superlative_of_a_plural() -> None:
    (anchor,) = parse_instruction("put it above the rightmost of the blocks").clauses[0].anchors
    assert anchor.noun == "block" and anchor.selectors[0].to_dict() == {"key": "right", "rank": 1}


def test_unknown_adjective_does_not_swallow_the_noun() -> None:
    (anchor,) = parse_instruction("put it left of the wobbly mug").clauses[0].anchors
    assert anchor.noun == "mug" and anchor.attributes == ("wobbly",)


def test_a_sentence_without_a_relation_says_what_was_understood() -> None:
    with pytest.raises(ParseError) as info:
        parse_instruction("please move the red mug, thanks")
    msg = str(info.value)
    assert "no spatial relation" in msg and "the red mug" in msg


# ------------------------------------------------------------------ scenes

#: XKCD colours no basic colour word names, far enough apart to tell in one scene
XKCD = [
    "dusty rose", "avocado", "burnt orange", "slate blue", "mustard", "teal green",
    "lavender", "maroon", "sea blue", "olive", "salmon", "periwinkle", "forest green",
    "mauve", "ochre", "navy blue", "tan", "aquamarine", "plum", "rust",
    "sky blue", "bright lime",
]  # fmt: skip


def colour_scene(names: list[str], label: str = "block") -> dict:
    from matplotlib.colors import XKCD_COLORS, to_rgb

    objs = []
    for k, name in enumerate(names):
        rgb = [int(round(255 * c)) for c in to_rgb(XKCD_COLORS["xkcd:" + name])]
        cx, cy = 40 + 60 * (k % 5), 40 + 60 * (k // 5)
        objs.append(
            {"id": k + 1, "label": label, "shape": "rect", "cx": cx, "cy": cy, "rx": 12,
             "ry": 12, "rgb": rgb}
        )  # fmt: skip
    return {"id": "colours", "height": 240, "width": 320, "objects": objs}


@pytest.mark.parametrize("group", [XKCD[:11], XKCD[11:]])
def test_xkcd_colour_word_alone_picks_the_object(group: list[str]) -> None:
    """Objects painted in XKCD colours, no attribute naming any colour: the colour word
    alone must pick the right one (22 colours in all)."""
    scene = build_scene(colour_scene(group))
    assert all(o.color is None for o in scene.objects)
    for k, name in enumerate(group):
        g = ground_query(parse_instruction(f"put it left of the {name} block"), scene)
        (resolved,) = g.resolved.values()
        assert [o.id for o in resolved.objects] == [k + 1], name


def test_basic_colour_word_names_a_shade_and_not_a_neighbour_hue() -> None:
    scene = build_scene(colour_scene(["pale pink", "medium blue"], label="mug"))
    g = ground_query(parse_instruction("left of the pink mug"), scene)
    assert [o.id for r in g.resolved.values() for o in r.objects] == [1]
    with pytest.raises(ObjectNotFoundError, match="the scene has"):
        ground_query(parse_instruction("left of the purple mug"), scene)


def test_category_nouns_find_their_objects() -> None:
    spec = colour_scene(["maroon", "olive", "tan"], label="ring")
    spec["objects"][1]["label"] = "apple"
    spec["objects"][2]["label"] = "block"
    scene = build_scene(spec)
    for word, oid in (("torus", 1), ("hoop", 1), ("fruit", 2), ("cube", 3), ("brick", 3)):
        g = ground_query(parse_instruction(f"left of the {word}"), scene)
        assert [o.id for r in g.resolved.values() for o in r.objects] == [oid], word
    with pytest.raises(ObjectNotFoundError, match="the scene has: ring #1"):
        ground_query(parse_instruction("left of the zebra"), scene)


def test_close_to_is_where_the_moved_objects_footprint_may_lie() -> None:
    # "close to X" is the pixels the moved object may cover (as the benchmark's ground
    # truth is): right up to X's clearance, out to the reach; the footprint-aware
    # placement, not a ring pushed outward by half the object, keeps it off X
    from scipy.ndimage import distance_transform_edt

    from c2fspace.core.placement import obstacle_mask, place_footprint, placed_footprint
    from c2fspace.core.region import Region

    spec = colour_scene(["maroon", "olive"], label="bowl")
    spec["objects"][0].update(cx=100, cy=120, rx=24, ry=24, shape="disc")
    spec["objects"][1].update(label="box", cx=230, cy=120, rx=10, ry=10)
    scene = build_scene(spec)
    g = ground_query(parse_instruction("put the box close to the bowl"), scene)
    assert g.target is not None and g.target.label == "box"
    sol = solve(g)
    bowl, box = scene.objects[0], scene.objects[1]
    gap = distance_transform_edt(~bowl.mask)
    reach = 0.6 * 49  # clip(0.6 s, 35, 80) px at 480 px height; this image is 240 tall
    assert sol.part.any() and float(gap[sol.part].min()) < 4.0
    assert float(gap[sol.part].max()) <= reach + 1.0
    region = Region(probability=sol.part.astype(np.float32), mask=sol.part)
    pl = place_footprint(region, box.mask, obstacles=obstacle_mask(sol.part, scene.objects, box))
    assert pl is not None and pl.fits
    placed = placed_footprint(box.mask, pl, scene.shape)
    assert not (placed & bowl.mask).any() and float(gap[placed].max()) <= reach + 1.0


def test_robustness_test_half_meets_the_targets() -> None:
    rep = evaluate("test")
    assert rep.total >= 300
    assert rep.pct(rep.resolved) >= 98.0, rep.failures[:3]
    assert rep.pct(rep.equal) >= 95.0, rep.mismatches[:3]


def test_robustness_set_has_two_fixed_halves() -> None:
    from c2fspace.reasoning.symbolic.robustness import load_samples

    samples = load_samples()
    assert len(samples) >= 600
    assert {s.split for s in samples} == {"tune", "test"}
    assert len({s.id for s in samples}) == len(samples)
    assert np.mean([s.split == "test" for s in samples]) == pytest.approx(0.5, abs=0.05)
