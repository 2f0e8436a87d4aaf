"""Distance rings ("as far from X as A is from B") and shade names for the one object
of a noun that is clearly that shade, on generated scenes (tests/reasoning/data)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from c2fspace.core.errors import ObjectNotFoundError
from c2fspace.core.scene import load_scene
from c2fspace.reasoning.symbolic import parse_instruction
from c2fspace.reasoning.symbolic.resolve import resolve_reference
from c2fspace.reasoning.symbolic.solver import ground_query, solve
from c2fspace.reasoning.symbolic.validators import check_semantic

SCENES = Path(__file__).parent / "data" / "heldout_scenes"


def _scene(sid: str):
    return load_scene(SCENES / f"scene-{sid}.json")


def _anchor_ids(text: str, sid: str) -> list[int]:
    q = parse_instruction(text)
    g = ground_query(q, _scene(sid))
    return [o.id for o in g.of(q.clauses[0].anchors[0]).objects]


@pytest.mark.parametrize(
    ("text", "factor", "pair"),
    [
        ("as far from the tray as the red cylinder is from the blue plate", 1.0, (2, 5)),
        ("put it twice as far from the tray as the red cylinder is", 2.0, (2, 1)),
        ("half as far from the plate as the ball is from the tray", 0.5, (6, 1)),
    ],
)
def test_a_distance_ring_is_near_x_at_the_distance_and_lands_there(text, factor, pair):
    sc = _scene("0000")
    q = parse_instruction(text)
    (c,) = q.clauses
    assert c.relation == "near" and c.distance is not None and c.distance.factor == factor
    g = ground_query(q, sc)
    assert [o.id for o in g.of(c.anchors[0]).objects] == [1 if "tray as" in text else 5]
    assert {g.of(r).objects[0].id for r in c.distance.between} == set(pair)
    sol = solve(g)
    ys, xs = np.nonzero(sol.part)
    ox, oy = g.of(c.anchors[0]).objects[0].centroid
    dist = g.distance_px(c)
    assert dist is not None
    assert abs(float(np.hypot(xs - ox, ys - oy).mean()) - dist) <= 0.25 * dist
    assert check_semantic(g, sol.part).passed


def test_as_far_below_x_as_a_is_from_b_is_the_spot_below():
    q = parse_instruction("three times as far below the domino as the bowl is from the ball")
    (c,) = q.clauses
    assert c.relation == "below" and c.distance is not None and c.distance.factor == 3.0


def test_keeping_a_gap_then_a_relation():
    q = parse_instruction(
        "keep the gap between the tray and the plate, but to the left of the domino"
    )
    (c,) = q.clauses
    assert c.relation == "left" and c.distance is not None
    assert [r.noun for r in c.distance.between] == ["tray", "plate"]


@pytest.mark.parametrize(
    ("text", "sid", "want"),
    [
        ("left of the navy cylinder", "0000", [3]),  # paint (29, 57, 165), not navy's own
        ("left of the lime tube", "0000", [4]),
        ("left of the teal cylinder", "0000", [4]),  # teal is nearer this green than the blue
        ("left of the navy block", "0010", [2]),  # the blue block, not the red one
        ("left of the charcoal bowl", "0005", [1]),
        ("left of the crimson block", "0010", [3]),
        ("left of the lavender mug", "0005", [6]),  # a light purple, for the only (purple) mug
        ("left of the sky blue plate", "0000", [5]),  # of the blue family, as its rim is
    ],
)
def test_a_shade_name_finds_the_clearly_closest_object(text, sid, want):
    assert _anchor_ids(text, sid) == want


@pytest.mark.parametrize(
    ("text", "sid"),
    [
        ("left of the red block", "0000"),  # a basic word never names the brown block
        ("left of the olive plate", "0000"),  # a green: the plate is blue and white
        ("left of the salmon mug", "0005"),  # a pink: the mug is purple
        ("left of the lime block", "0004"),  # a green: the blocks are yellow
    ],
)
def test_a_shade_too_far_from_every_object_is_not_found(text, sid):
    q = parse_instruction(text)
    with pytest.raises(ObjectNotFoundError):
        resolve_reference(q.clauses[0].anchors[0], _scene(sid))
