"""References → scene objects: nouns with synonyms, colours, qualifiers, selectors.

A :class:`~.query.Reference` resolves against ``Scene.objects`` in four steps:
the noun (exact label, then a synonym, then the head word: "block" finds a
"jenga block" only when no plain block is there), the colour (the object's
``color`` attribute, or a colour estimated from its pixels when the scene has
none), relative qualifiers ("inside the tray") as filters, and selectors
("leftmost", "second from the right", "closest to the duck", "biggest") as
rankings. An anchor that still names several objects keeps all of them and is
flagged ambiguous.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

import numpy as np

from c2fspace.core.errors import ObjectNotFoundError
from c2fspace.core.masks import polygon_mask
from c2fspace.core.scene import Scene, SceneObject
from c2fspace.reasoning.symbolic.lexicon import COLOURS, NOUNS, tokenize
from c2fspace.reasoning.symbolic.query import Qualifier, Reference, Selector
from c2fspace.reasoning.symbolic.words import word_groups, word_set

__all__ = ["Resolved", "resolve_reference", "object_colour", "same_noun", "TABLE"]

TABLE = "table"

#: canonical noun → nouns it may stand for when the scene has none of its own kind
RELATED_NOUNS: dict[str, tuple[str, ...]] = word_groups("related_nouns")
#: the related nouns of the same kind ("brick" for a block, "donut" for a ring): a colour
#: may pick one of them over the noun's own objects ("the blue brick" is the blue block
#: when the lego brick is green), where another related noun only stands in when the
#: scene has none of the noun's kind ("the black mug" is not the black bowl)
KINDRED_NOUNS: dict[str, tuple[str, ...]] = word_groups("kindred_nouns")

#: word → the canonical nouns it may name ("bin" is a tray or a box)
_SYNONYM_OF: dict[str, set[str]] = {}
for _canon, _words in NOUNS.items():
    for _w in (_canon, *_words):
        _SYNONYM_OF.setdefault(" ".join(tokenize(_w)), set()).add(_canon)


@dataclass(frozen=True, eq=False)
class Resolved:
    """A reference's objects in the scene.

    Attributes:
        reference: what was asked for.
        objects: the objects it names (one, unless plural or ambiguous).
        candidates: every object of the same noun and colour before qualifiers and
            selectors: the distractors a semantic check must tell apart.
        table: the reference is the table itself ("the left side of the table").
    """

    reference: Reference
    objects: tuple[SceneObject, ...]
    candidates: tuple[SceneObject, ...]
    table: bool = False

    @property
    def ambiguous(self) -> bool:
        return len(self.objects) > 1 and not self.reference.plural

    def describe(self) -> str:
        if self.table:
            return "the table"
        return " / ".join(o.describe() for o in self.objects)


#: same_noun's levels of a label broader than the word ("container" for "bowl"), of a
#: related noun of the same kind and of another related noun
BROADER, KINDRED, RELATED = 2.4, 2.5, 2.6
#: noun → the outline it has seen from above ("square": block, box, tray; "round": bowl,
#: plate, ring, cylinder, ball), for objects named only by a broader label or a related
#: noun: "the box" is the cube, not the round container
NOUN_SHAPES: dict[str, str] = {
    noun: shape for shape, nouns in word_groups("noun_shapes").items() for noun in nouns
}
#: the convex hull of a "square" outline fills at least this much of its smallest
#: enclosing rectangle; a "round" one at most the second (a disc fills pi / 4)
SQUARE_FILL, ROUND_FILL = 0.9, 0.86


def _tier(level: float) -> int:
    """Colour chooses within a tier of noun levels: the label, a synonym or a broader
    label (0); the head word (1); a related noun of the same kind (2); another related
    noun (3); any object (4)."""
    if level <= 1 or level == BROADER:
        return 0
    if level <= 2:
        return 1
    return 2 if level == KINDRED else 3 if level == RELATED else 4


def outline(obj: SceneObject) -> str | None:
    """ "square" or "round": how much of its smallest enclosing rectangle the convex
    hull of the object's mask fills (None when in between, or too small to tell)."""
    import cv2

    if obj.area < 30:
        return None
    ys, xs = np.nonzero(obj.mask)
    pts = np.stack([xs, ys], axis=1).astype(np.float32)
    hull = cv2.convexHull(pts)
    (_, _), (w, h), _ = cv2.minAreaRect(hull)
    if w * h <= 0:
        return None
    fill = float(cv2.contourArea(hull)) / float(w * h)
    return "square" if fill >= SQUARE_FILL else "round" if fill <= ROUND_FILL else None


#: words for a box that only a container can be ("the crate" is never a block)
CONTAINER_WORDS = word_set("container_words")


def _kind_contradicts(ref: Reference, obj: SceneObject) -> bool:
    """Whether ``obj``, named only loosely by ``ref`` (a broader, kindred or related
    label), cannot be what the words say: another outline than the noun's ("the round
    one"), or not a container for a container word ("the crate" and a block)."""
    if ref.word in CONTAINER_WORDS and not obj.is_container:
        return True
    return _shape_contradicts(ref.noun, obj)


def _shape_contradicts(noun: str, obj: SceneObject) -> bool:
    want = NOUN_SHAPES.get(noun)
    if want is None:
        return False
    have = outline(obj)
    return have is not None and have != want


def canonical_nouns(word: str | None) -> set[str]:
    """The lexicon's canonical nouns for a label or a noun ("cup" → {"mug"})."""
    if not word:
        return set()
    key = " ".join(tokenize(word))
    return _SYNONYM_OF.get(key, {key})


#: one word spelled two ways ("the disc" is the object labelled "disk", not the cylinder)
_SPELLINGS = {"disc": "disk", "discs": "disks", "grey": "gray"}


def _spelled(words: str) -> str:
    return " ".join(_SPELLINGS.get(w, w) for w in words.split())


def _head_is(label: str | None, word: str) -> bool:
    """Whether ``label`` ends in ``word`` ("water bottle" and "bottle")."""
    if not label:
        return False
    lab, w = _spelled(" ".join(tokenize(label))).split(), _spelled(word).split()
    return lab[-len(w) :] == w


def same_noun(label: str | None, noun: str) -> float | None:
    """How well ``label`` matches ``noun``: 0 exact (or a word of the noun's one synonym
    group: a "cube" label for "block"), 1 a synonym or a category word that covers it ("the
    container" for a tray), 2 head word, 2.4 a label broader than the noun ("container"
    for "bowl"), 2.5 a related noun of the same kind (words.json ``kindred_nouns``: a block
    for "brick"), 2.6 another related noun (``related_nouns``: a bowl for "mug"), 3 any
    object ("the thing"), None not at all."""
    if noun == "object":
        return 3
    if not label:
        return None
    lab = " ".join(tokenize(label))
    if lab == noun:
        return 0
    in_label, in_noun = canonical_nouns(lab), canonical_nouns(noun)
    if in_label & in_noun:
        if in_label == in_noun:  # a "cube" label for "the blocks": one word group
            return 0
        if in_label <= in_noun:  # "the container" for a tray
            return 1
        # a label broader than the word ("container" for "the bowl") may be one
        return BROADER
    head_l = lab.split()[-1] if lab else ""
    head_n = noun.split()[-1]
    if head_l == head_n or canonical_nouns(head_l) & canonical_nouns(noun):
        return 2
    if canonical_nouns(head_n) & canonical_nouns(lab):
        return 2
    words = lab.split()
    if len(words) > 1 and noun in words[:-1] and len(noun) >= 3:
        return 2  # "the soda" for a "soda can", "the coffee" for a "coffee mug"
    near = {r for c in canonical_nouns(noun) for r in RELATED_NOUNS.get(c, ())}
    if canonical_nouns(lab) & near:  # "the brick" finds a block when no lego brick is there
        kin = {r for c in canonical_nouns(noun) for r in KINDRED_NOUNS.get(c, ())}
        return KINDRED if canonical_nouns(lab) & kin else RELATED
    return None


def resolve_reference(ref: Reference, scene: Scene, depth: int = 0) -> Resolved:
    """Find the objects a reference names.

    Raises:
        ObjectNotFoundError: no object of that noun (and colour, and qualifier) is
            in the scene; the message lists what the scene has.
    """
    if ref.noun == TABLE:
        return Resolved(ref, (), (), table=True)
    if ref.object_id is not None:
        return _by_id(ref, scene, depth)
    try:
        return _resolve(ref, scene, depth)
    except ObjectNotFoundError as first:
        outer = _trailing_colour_outward(ref)
        if outer is not None:
            try:
                return _resolve(outer, scene, depth)
            except ObjectNotFoundError:
                pass
        if ref.color is not None and ref.selectors:
            # "the green block, second from the left": the rank among all the blocks,
            # the colour saying what that one is
            try:
                found = _resolve(replace(ref, color=None), scene, depth)
            except ObjectNotFoundError:
                found = None
            if found is not None and len(found.objects) == 1:
                if coloured_as(ref.color, list(found.objects), scene, loose=True):
                    return Resolved(ref, found.objects, found.candidates)
        if ref.alternative is not None:  # "the box or crate": the other name
            try:
                return resolve_reference(ref.alternative, scene, depth)
            except ObjectNotFoundError:
                pass
        raise first


#: "the tray that is green": a colour in a relative clause after the noun
_TRAILING_COLOUR = re.compile(r"\b(?:that|which) (?:is|are)\b")


def _trailing_colour_outward(ref: Reference) -> Reference | None:
    """ "the thing in the tray that is green": the relative clause may say the colour of
    the outer object (the thing), not of the one named just before it (the tray). The
    reference with that colour moved out, when the words allow it; else None."""
    if ref.color is not None or not ref.qualifiers:
        return None
    q = ref.qualifiers[-1]
    inner = q.anchor
    if inner.color is None or not _TRAILING_COLOUR.search(inner.text):
        return None
    inner = replace(inner, color=None)
    return replace(
        ref, color=q.anchor.color, qualifiers=(*ref.qualifiers[:-1], replace(q, anchor=inner))
    )


def _resolve(ref: Reference, scene: Scene, depth: int) -> Resolved:
    """:func:`resolve_reference` of a reference that is neither the table nor an id."""
    levels: dict[float, list[SceneObject]] = {}
    for obj in scene.objects:
        lv = same_noun(obj.label, ref.noun)
        if lv is None and ref.word in CONTAINER_WORDS and obj.is_container:
            lv = RELATED  # "the bin" when the scene's containers are bowls
        if lv is not None and lv >= BROADER and _kind_contradicts(ref, obj):
            continue
        if lv is not None:
            levels.setdefault(lv, []).append(obj)
    if not levels:
        raise _not_found(ref, scene, f"no {ref.noun}")
    cands = levels[min(levels)]
    if ref.plural and ref.color is None:
        # "the two bowls" when the scene labels one bowl and one container: a plural of
        # one best-named object takes the next names of the same tier (a broader label)
        want = ref.count or 2
        for lv in sorted(levels):
            if len(cands) >= want:
                break
            if lv > min(levels) and _tier(lv) == _tier(min(levels)):
                cands = cands + levels[lv]
    loose: list[SceneObject] | None = None
    if not (ref.plural or ref.selectors or ref.color) and ref.word and min(levels) == 0:
        # "the cube" when the scene labels one object "cube" and others "block": that one
        # ("the third cube from the right", "the blue block" still count them all)
        word = _spelled(ref.word)
        exact = [o for o in cands if o.label and _spelled(" ".join(tokenize(o.label))) == word]
        if exact:
            loose, cands = cands, exact
    if (
        not (ref.plural or ref.selectors)
        and ref.word
        and not any(_head_is(o.label, ref.word) for o in cands)
    ):
        # "the bottle" when the lexicon's cylinders are two soda cans (a synonym) and a
        # water bottle (a head word): the one whose label ends in the word said
        headed = [o for lv in sorted(levels) for o in levels[lv] if _head_is(o.label, ref.word)]
        if headed:
            loose, cands = cands, headed
    if ref.color is not None:
        # a colour chooses among the objects the noun names (its label, a synonym, a
        # broader label: "the grey container" is the grey bowl, not the white container),
        # then among those it names more loosely: "the red cube" when the red one is a
        # lego brick
        tiers: dict[int, list[SceneObject]] = {}
        for lv in sorted(levels):
            tiers.setdefault(_tier(lv), []).extend(levels[lv])
        coloured: list[SceneObject] = []
        own = [o for lv in sorted(levels) if lv <= 1 for o in levels[lv]]
        for tier in sorted(tiers):
            if tier == 3 and (0 in tiers or 1 in tiers):
                break  # the scene has the noun's own kind: a stand-in may not take its colour
            if tier == 0 and own and ref.color not in COLOURS:
                # a shade name that fits an object the noun names by its label or a
                # synonym: that one, before a broader label closer in shade ("the tan
                # bowl" is the brown bowl, not the orange "container")
                coloured = coloured_as(ref.color, own, scene)
            if not coloured:
                coloured = coloured_as(ref.color, tiers[tier], scene)
            if coloured or min(levels) >= 3:
                break
        if not coloured:
            # a shade name for the one object of the noun that is clearly that shade-ish
            coloured = coloured_as(ref.color, cands, scene, loose=True)
        if not coloured:
            raise _not_found(ref, scene, f"no {ref.color} {ref.noun}")
        cands = coloured
    # without a colour, a qualifier that holds for none of the best-named objects may
    # hold for those named more loosely ("the box with the cube in it" is the tray when
    # the scene has blocks), but not for a stand-in when the noun's own kind is there
    groups = [cands]
    if ref.qualifiers and loose is not None:
        # ... and one that holds for none of the exact label's holds for its synonyms
        # ("the block between the green one and the yellow one" is the blue cube)
        groups.append(loose)
    if ref.color is None and ref.qualifiers:
        own = any(_tier(lv) <= 1 for lv in levels)
        groups += [
            levels[lv] for lv in sorted(levels) if lv > min(levels) and not (own and lv == RELATED)
        ]
    failure: ObjectNotFoundError | None = None
    for group in groups:
        try:
            return _select(ref, group, scene, depth)
        except ObjectNotFoundError as e:
            failure = failure or e
    assert failure is not None
    raise failure


def _select(ref: Reference, cands: list[SceneObject], scene: Scene, depth: int) -> Resolved:
    """Attributes, qualifiers and selectors applied to a reference's candidates."""
    from c2fspace.reasoning.symbolic.colours import is_colour_word

    negated = [w[3:] for w in ref.attributes if w.startswith("not") and is_colour_word(w[3:])]
    attributes = tuple(w for w in ref.attributes if not (w.startswith("not") and w[3:] in negated))
    for name in negated:
        # "the cylinder that is not red" (tokenised "the notred cylinder"): the others
        named = coloured_as(name, cands, scene)
        cands = [o for o in cands if not any(o is n for n in named)]
        if not cands:
            raise _not_found(ref, scene, f"no {ref.noun} that is not {name}")
    if attributes:
        tagged = [o for o in cands if _has_attributes(o, attributes)]
        if tagged:
            cands = tagged
        elif not ref.plural:
            # "the pale bowl", "the dark block": the one whose pixels are lightest (darkest)
            cands = _by_lightness(attributes, cands, scene) or cands
    candidates = tuple(cands)
    chosen = list(cands)
    hoisted: list[Selector] = []
    for q in ref.qualifiers:
        q, sel = _hoisted(q, scene, depth)
        if sel is not None:
            hoisted.append(sel)
        chosen = _apply_qualifier(q, chosen, scene, depth)
        if not chosen:
            raise _not_found(ref, scene, f"no {ref.noun} {q.relation} {q.anchor.text}")
    selectors = list(ref.selectors) + hoisted
    while selectors:
        s = selectors.pop(0)
        corner = _corner(s, selectors[0]) if selectors and not ref.plural else None
        if corner is not None:  # "the top left ball": the one nearest that corner
            selectors.pop(0)
            chosen = _corner_pick(corner, chosen, scene)
        else:
            chosen = _apply_selector(s, chosen, scene, depth, ref if ref.plural else None)
        if not chosen:
            raise _not_found(
                ref, scene, f"only {len(candidates)} {ref.noun}(s), cannot pick that one"
            )
    return Resolved(ref, tuple(chosen), candidates)


#: attribute words that say how light an object looks: +1 the lightest, -1 the darkest
LIGHTNESS_WORDS = {"pale": 1, "light": 1, "bright": 1, "dark": -1, "deep": -1}
#: the lightest (darkest) object must be this much lighter (darker) than the next, CIELAB L*
LIGHTNESS_GAP = 15.0


def _by_lightness(
    words: tuple[str, ...], cands: list[SceneObject], scene: Scene
) -> list[SceneObject] | None:
    """The one candidate a lightness word picks by its pixels' median CIELAB lightness
    ("the pale bowl": the white one, not the pink one), or None when no word says
    lightness, there is one candidate, or no candidate stands out by
    :data:`LIGHTNESS_GAP`."""
    from c2fspace.reasoning.symbolic.colours import rgb_to_lab

    sign = next((LIGHTNESS_WORDS[w] for w in words if w in LIGHTNESS_WORDS), None)
    if sign is None or len(cands) < 2:
        return None
    image = scene.image
    levels = [
        float(np.median(rgb_to_lab(image[o.mask].astype(np.float64))[:, 0])) if o.area else 0.0
        for o in cands
    ]
    order = sorted(range(len(cands)), key=lambda k: -sign * levels[k])
    if abs(levels[order[0]] - levels[order[1]]) < LIGHTNESS_GAP:
        return None
    return [cands[order[0]]]


def _hoisted(q: Qualifier, scene: Scene, depth: int) -> tuple[Qualifier, Selector | None]:
    """ "the object in the tray nearest the duck": when the qualifier's object is one of
    a kind without its last "nearest X" / "farthest from X" (one tray), that pick is the
    outer reference's (the object nearest the duck, among those in the tray). Returns the
    qualifier without the pick and the pick, or ``(q, None)``."""
    sels = q.anchor.selectors
    if not sels or sels[-1].key not in ("closest", "farthest") or q.anchor.plural:
        return q, None
    plain = replace(q.anchor, selectors=sels[:-1])
    try:
        one = len(resolve_reference(plain, scene, depth + 1).objects) == 1
    except ObjectNotFoundError:
        return q, None
    return (replace(q, anchor=plain), sels[-1]) if one else (q, None)


def _by_id(ref: Reference, scene: Scene, depth: int) -> Resolved:
    """The object a reference names by its id ("tray #1", "#5"); its noun, colour and
    qualifiers, when given, must fit it (a mistyped id is an error, not another object)."""
    found = [o for o in scene.objects if o.id == ref.object_id]
    if not found:
        raise _not_found(ref, scene, f"no object #{ref.object_id}")
    obj = found[0]
    level = same_noun(obj.label, ref.noun) if ref.noun != "object" else 0
    if level is None or level > BROADER:  # "the plate #1" when #1 is the tray
        raise _not_found(ref, scene, f"#{ref.object_id} is {obj.describe()}, not a {ref.noun}")
    if ref.color is not None and not coloured_as(ref.color, [obj], scene, loose=True):
        raise _not_found(ref, scene, f"#{ref.object_id} is {obj.describe()}, not {ref.color}")
    for q in ref.qualifiers:  # "the cylinder #2 in the tray" when #2 is not in it
        if not _apply_qualifier(q, [obj], scene, depth):
            what = f"#{ref.object_id} is {obj.describe()}, not {q.relation} {q.anchor.text}"
            raise _not_found(ref, scene, what)
    return Resolved(ref, (obj,), (obj,))


def _not_found(ref: Reference, scene: Scene, what: str) -> ObjectNotFoundError:
    have = ", ".join(scene.labels()) or "no objects"
    return ObjectNotFoundError(
        f"cannot find {ref.text or ref.noun!r} ({what}) in the scene; the scene has: {have}"
    )


#: shape adjectives read from the mask's outline when no attribute says them
SHAPE_ADJECTIVES = {
    "round": "round",
    "rounded": "round",
    "circular": "round",
    "roundish": "round",
    "disc": "round",
    "square": "square",
    "squared": "square",
    "squarish": "square",
    "rectangular": "square",
    "boxy": "square",
    "angular": "square",
}


def _has_attributes(obj: SceneObject, words: tuple[str, ...]) -> bool:
    """Every word is one of the object's attribute values (or true keys), or a shape
    adjective ("round", "rectangular") its mask's :func:`outline` shows."""
    values = {str(v).lower() for v in obj.attributes.values() if isinstance(v, str | bool)}
    values |= {str(k).lower() for k, v in obj.attributes.items() if v is True}
    for w in words:
        if w in values:
            continue
        shape = SHAPE_ADJECTIVES.get(w)
        if shape is None or outline(obj) != shape:
            return False
    return True


# ----------------------------------------------------------------------------- qualifiers


def _apply_qualifier(
    q: Qualifier, objs: list[SceneObject], scene: Scene, depth: int
) -> list[SceneObject]:
    anchor = resolve_reference(q.anchor, scene, depth + 1)
    if anchor.table:
        return objs
    if q.second is not None:
        return _between_qualifier(objs, anchor, resolve_reference(q.second, scene, depth + 1))
    others = [o for o in objs if all(o is not a for a in anchor.objects)]
    if not others:
        return []
    scores = np.array(
        [max(_relation_score(q.relation, o, a, scene) for a in anchor.objects) for o in others]
    )
    if q.relation in ("near", "far"):
        # "the block next to the duck" is the one nearest it (and "far" the farthest)
        return [others[int(np.argmax(scores))]]
    kept = scores > 0.5
    keep = [o for o, k in zip(others, kept, strict=True) if k]
    if len(keep) > 1 and q.relation in ("left", "right", "above", "below"):
        # "the block left of the cube" with two blocks on its left: the one beside it,
        # when it is clearly the nearer (the far one is left of the near one too)
        gaps = sorted((min(_gap(o, a) for a in anchor.objects), i) for i, o in enumerate(keep))
        if gaps[0][0] <= BESIDE_SHARE * gaps[1][0]:
            return [keep[gaps[0][1]]]
        # "the thing left of the green block": the one straight that way, not one up
        # and to the left of it, when only one lies within ~25 degrees of the direction
        ks = np.sort(scores[kept])
        if ks[-1] >= STRAIGHT_SCORE and ks[-2] < ASKEW_SCORE:
            return [keep[int(np.argmax(scores[kept]))]]
    return keep


#: "the block between A and B": its centre projects onto the segment from A's centre to
#: B's within this share of each end, and lies off it by at most this share of its length
BETWEEN_ENDS, BETWEEN_WIDTH = 0.15, 0.35


def _between_qualifier(
    objs: list[SceneObject], first: Resolved, second: Resolved
) -> list[SceneObject]:
    """The objects of ``objs`` (other than the two named) whose centres lie between an
    object of ``first`` and one of ``second`` (see :data:`BETWEEN_ENDS`); of several, the
    one nearest the segment's middle when it is clearly the nearest (:data:`BESIDE_SHARE`)."""
    if first.table or second.table:
        return []
    named = [*first.objects, *second.objects]
    best: dict[int, float] = {}
    for o in objs:
        if any(o is n for n in named):
            continue
        p = np.asarray(o.centroid, dtype=float)
        for a in first.objects:
            for b in second.objects:
                pa, pb = np.asarray(a.centroid, dtype=float), np.asarray(b.centroid, dtype=float)
                ab = pb - pa
                length = float(np.hypot(*ab))
                if a is b or length < 1.0:
                    continue
                t = float(np.dot(p - pa, ab)) / length**2
                off = abs(float(ab[0] * (p - pa)[1] - ab[1] * (p - pa)[0])) / length
                if BETWEEN_ENDS < t < 1.0 - BETWEEN_ENDS and off <= BETWEEN_WIDTH * length:
                    mid = float(np.hypot(*(p - (pa + pb) / 2.0)))
                    best[id(o)] = min(best.get(id(o), np.inf), mid)
    keep = [o for o in objs if id(o) in best]
    if len(keep) > 1:
        ranked = sorted(keep, key=lambda o: best[id(o)])
        if best[id(ranked[0])] <= BESIDE_SHARE * best[id(ranked[1])]:
            return [ranked[0]]
    return keep


#: of several objects in a direction from an anchor, the nearest is "the one" in that
#: direction when its centre is at most this share of the next one's distance away
BESIDE_SHARE = 0.6
#: a direction qualifier's scores (0.5 + 0.5 cos of the angle off the direction): "the one"
#: that way when it alone is within ~25 degrees (0.95) and the others over ~53 (0.8)
STRAIGHT_SCORE, ASKEW_SCORE = 0.95, 0.8


def _gap(obj: SceneObject, anchor: SceneObject) -> float:
    """Centre-to-centre distance in pixels."""
    (ox, oy), (ax, ay) = obj.centroid, anchor.centroid
    return float(np.hypot(ox - ax, oy - ay))


def _relation_score(relation: str, obj: SceneObject, anchor: SceneObject, scene: Scene) -> float:
    """How well ``obj`` stands in ``relation`` to ``anchor``, in [0, 1]."""
    ox, oy = obj.centroid
    ax, ay = anchor.centroid
    dx, dy = ox - ax, oy - ay
    dist = float(np.hypot(dx, dy)) + 1e-6
    if relation == "inside":
        hull = container_interior(anchor)
        return float(hull[obj.mask].mean()) if obj.area else 0.0
    if relation == "outside":
        hull = container_interior(anchor)
        return 1.0 - float(hull[obj.mask].mean()) if obj.area else 0.0
    if relation == "contains":  # "the bowl with the ball in it": the anchor is inside obj
        hull = container_interior(obj)
        return float(hull[anchor.mask].mean()) if anchor.area else 0.0
    if relation in ("near", "far"):
        diag = float(np.hypot(*scene.shape))
        s = 1.0 - min(dist / diag, 1.0)
        return s if relation == "near" else 1.0 - s
    direction = {"left": (-1, 0), "right": (1, 0), "above": (0, -1), "below": (0, 1)}[relation]
    cos = (dx * direction[0] + dy * direction[1]) / dist
    return float(0.5 + 0.5 * cos) if cos > 0.3 else 0.0


def container_interior(obj: SceneObject) -> np.ndarray:
    """bool (H, W): the part of a container (or any object) something can be put in or on.

    The scene's ``interior`` polygon when it has one (``[[x, y], ...]`` pixels, as the
    benchmark's scene files give for containers), else the filled convex hull of the
    visible mask (which includes what objects inside it hide).
    """
    mask = obj.mask
    filled = polygon_mask(obj.attributes.get("interior"), mask.shape)
    if filled is not None:
        return filled
    from skimage.morphology import convex_hull_image

    if not mask.any():
        return mask.copy()
    return convex_hull_image(mask)


def interior_part(obj: SceneObject, part: tuple[str, ...]) -> np.ndarray:
    """bool (H, W): the part of ``obj``'s interior (:func:`container_interior`) on the
    sides ``part`` of its middle, in image axes ("left", "right", "above", "below"):
    one side is that half of its bounding box, two sides ("above", "left") its quarter,
    "in the top left corner of the tray". Empty ``part``: the whole interior."""
    inner = container_interior(obj)
    if not part or not inner.any():
        return inner
    ys, xs = np.nonzero(inner)
    cx, cy = (xs.min() + xs.max()) / 2.0, (ys.min() + ys.max()) / 2.0
    h, w = inner.shape
    gx, gy = np.arange(w)[None, :], np.arange(h)[:, None]
    keep = np.ones((h, w), dtype=bool)
    for side in part:
        keep &= {"left": gx <= cx, "right": gx >= cx, "above": gy <= cy, "below": gy >= cy}[side]
    return inner & keep


# ----------------------------------------------------------------------------- selectors


#: sides a plural phrase's position keeps ("the dominoes on the left"): key → (axis, sign)
_SIDES = {"left": (0, -1.0), "right": (0, 1.0), "top": (1, -1.0), "bottom": (1, 1.0)}


def _corner(a: Selector, b: Selector) -> tuple[str, str] | None:
    """``(vertical, horizontal)`` when two selectors name a corner together ("the top
    left ball", "the ball at the bottom right"), else None."""
    if a.rank != 1 or b.rank != 1 or a.anchor is not None or b.anchor is not None:
        return None
    keys = {a.key, b.key}
    vertical = keys & {"top", "bottom"}
    horizontal = keys & {"left", "right"}
    if len(vertical) == 1 and len(horizontal) == 1:
        return next(iter(vertical)), next(iter(horizontal))
    return None


def _corner_pick(
    corner: tuple[str, str], objs: list[SceneObject], scene: Scene
) -> list[SceneObject]:
    """The object nearest the image corner ``(vertical, horizontal)``: the smallest sum of
    its centroid's distances to the two sides, each over the image's size on that axis."""
    if not objs:
        return objs
    h, w = scene.shape
    cents = np.array([o.centroid for o in objs], dtype=np.float64)
    u = cents[:, 0] / w if corner[1] == "left" else 1.0 - cents[:, 0] / w
    v = cents[:, 1] / h if corner[0] == "top" else 1.0 - cents[:, 1] / h
    return [objs[int(np.argmin(u + v))]]


def _apply_selector(
    s: Selector,
    objs: list[SceneObject],
    scene: Scene,
    depth: int,
    plural: Reference | None = None,
) -> list[SceneObject]:
    """The objects a selector keeps: one by rank; for a plural phrase (``plural``) and a
    side ("the two balls on the left", "the dominoes on the left"), its ``count`` first
    from that side, or (no count) those in the group's half on that side."""
    if not objs:
        return objs
    if plural is not None and s.key in _SIDES and s.rank == 1 and len(objs) > 1:
        axis, sign = _SIDES[s.key]
        pos = np.array([o.centroid[axis] for o in objs], dtype=np.float64) * sign
        order = np.argsort(-pos, kind="stable")
        if plural.count is not None:
            return [objs[int(k)] for k in order[: plural.count]]
        mid = (pos.max() + pos.min()) / 2.0
        return [objs[int(k)] for k in order if pos[int(k)] > mid]
    cents = np.array([o.centroid for o in objs], dtype=np.float64)
    if s.key in ("closest", "farthest"):
        if s.anchor is None:  # Selector guarantees an anchor for these keys
            return []
        anchor = resolve_reference(s.anchor, scene, depth + 1)
        pool = [o for o in objs if all(o is not a for a in anchor.objects)]
        if not pool:
            return []
        cents = np.array([o.centroid for o in pool], dtype=np.float64)
        acent = np.array([a.centroid for a in anchor.objects], dtype=np.float64)
        d = np.linalg.norm(cents[:, None, :] - acent[None, :, :], axis=2).min(axis=1)
        key = d if s.key == "closest" else -d
        objs = pool
    elif s.key == "left":
        key = cents[:, 0]
    elif s.key == "right":
        key = -cents[:, 0]
    elif s.key == "top":
        key = cents[:, 1]
    elif s.key == "bottom":
        key = -cents[:, 1]
    elif s.key == "isolated":
        # "the lone domino", "the ball that is by itself": the one whose nearest other
        # object (any kind, by centroid) is farthest away
        every = np.array([o.centroid for o in scene.objects], dtype=np.float64)
        d = np.linalg.norm(cents[:, None, :] - every[None, :, :], axis=2)  # (objs, scene)
        d[np.array([[q is o for q in scene.objects] for o in objs])] = np.inf  # itself
        gaps = d.min(axis=1)  # a scene of one object: no other, no gap
        key = -np.where(np.isfinite(gaps), gaps, 0.0)
    elif s.key == "largest":
        key = -np.array([o.area for o in objs], dtype=np.float64)
    elif s.key == "smallest":
        key = np.array([o.area for o in objs], dtype=np.float64)
    elif s.key == "central":
        key = _central_key(cents, scene)
    else:
        key = _middle_key(cents)
    order = np.argsort(key, kind="stable")
    rank = s.rank - 1 if s.rank > 0 else len(objs) + s.rank
    if not 0 <= rank < len(objs):
        return []
    return [objs[int(order[rank])]]


#: a group whose centroids spread at least this many times more down the image than
#: across it is a column: its middle is the median down it (else across it)
COLUMN_SPREAD = 2.0


def _middle_key(cents: np.ndarray) -> np.ndarray:
    """Rank key of "the middle X" for centroids ``cents`` (n, 2), image pixels (x, y): the
    distance to the group's median x (y in a column, :data:`COLUMN_SPREAD`), the other
    axis breaking ties."""
    spread = np.ptp(cents, axis=0)
    axis = 1 if spread[1] >= COLUMN_SPREAD * spread[0] else 0
    other = 1 - axis
    return np.abs(cents[:, axis] - np.median(cents[:, axis])) + 1e-3 * np.abs(
        cents[:, other] - np.median(cents[:, other])
    )


def _central_key(cents: np.ndarray, scene: Scene) -> np.ndarray:
    """Rank key of "the X in the middle (of the table)" for centroids ``cents`` (n, 2),
    image pixels (x, y): the distance to the workspace's centroid (the table's middle)."""
    ys, xs = np.nonzero(scene.workspace_mask())
    h, w = scene.shape
    centre = np.array([xs.mean(), ys.mean()]) if len(xs) else np.array([w / 2.0, h / 2.0])
    return np.linalg.norm(cents - centre[None, :], axis=1)


# ----------------------------------------------------------------------------- colour


#: an object may be called by a colour word when the chance that the word and the object
#: share a colour family (the dot product of their family weights) is at least this
FAMILY_MIN = 0.2
#: a basic word names every object it names at least this share as well as the best one
FAMILY_TIE = 0.8
#: objects this close (CIEDE2000) to the best match's difference count as that shade too
COLOUR_TIE_DE = 3.0
#: an object's ``color`` attribute and its pixels each weigh this much in its families
ATTRIBUTE_WEIGHT = 0.5


def coloured_as(
    name: str, objs: list[SceneObject], scene: Scene, loose: bool = False
) -> list[SceneObject]:
    """The objects of ``objs`` that a colour word names.

    First the objects whose ``color`` attribute is the word itself (or its basic
    synonym). Otherwise the word is grounded in pixels through colour families
    (:mod:`.colours`): each object's families are the vote of its pixels' colours,
    mixed half and half with its ``color`` attribute's family when it has one; the
    word's are its own family (a basic word, a head word) or the vote of its colour. An
    object can be called by the word when they share a family with a chance of at least
    :data:`FAMILY_MIN` (a blue mug is never "purple", a brown block never "red"; a
    greyish-blue block is "blue" and "navy"). Of those, a basic word names the ones it
    names best (its family's chance, times that chance over the object's likeliest
    family's; all within :data:`FAMILY_TIE` of the best), a shade name the ones
    closest to its colour by CIEDE2000 (within :data:`COLOUR_TIE_DE`: "salmon" for the
    salmon block, not the rose one). With ``loose`` (the resolver's last try, on the
    noun's own objects), a shade name whose head family fits none is read by the vote
    of its own colour ("teal", a cyan, is also a green and a blue: the green cylinder
    when no object is cyan), never a basic word.
    """
    from c2fspace.reasoning.symbolic.colours import colour_distance, name_families, name_rgb

    exact = [o for o in objs if _said_colour(o) == COLOURS.get(name, name)]
    word = name_families(name, by_colour=loose and name not in COLOURS)
    if exact or not objs or word is None:
        return exact
    w = np.asarray(word)
    chance: dict[int, float] = {}
    typical: dict[int, float] = {}
    looks_of: dict[int, np.ndarray] = {}
    for k, o in enumerate(objs):
        fams = object_families(scene, o)
        if fams is None:
            continue
        chance[k] = float(w @ fams)
        typical[k] = max(float(np.max(fams)), 1e-9)
        looks = []
        if o.area:
            looks.append(np.median(scene.image[o.mask].reshape(-1, 3), axis=0))
        said = o.color
        rgb = name_rgb(" ".join(tokenize(said))) if isinstance(said, str) and said else None
        if rgb is not None:  # "crimson" finds the object whose attribute says "red"
            looks.append(rgb)
        if looks:
            looks_of[k] = np.asarray(looks, dtype=np.float64)
    fit = [k for k, c in chance.items() if c >= FAMILY_MIN]
    if fit and name in COLOURS:
        # how well the word names each object: its chance of the word's family, times how
        # near that is to its likeliest family ("brown" for the brown bowl, not the
        # orange one whose dark rim is brown too)
        score = {k: chance[k] * chance[k] / typical[k] for k in fit}
        top = max(score.values())
        return [objs[k] for k in fit if score[k] >= FAMILY_TIE * top]
    dist = {k: float(colour_distance(name, looks_of[k]).min()) for k in looks_of}
    shaded = [k for k in fit if k in dist]
    if shaded:
        top = min(dist[k] for k in shaded)
        return [objs[k] for k in shaded if dist[k] <= top + COLOUR_TIE_DE]
    return []


def _said_colour(obj: SceneObject) -> str | None:
    """The canonical colour of an object's ``color`` attribute, or None."""
    c = obj.color
    if not isinstance(c, str) or not c:
        return None
    return COLOURS.get(c.lower(), c.lower())


def object_families(scene: Scene, obj: SceneObject) -> np.ndarray | None:
    """float (len(FAMILIES),): the object's colour families, from its pixels and, half
    and half, its ``color`` attribute's family (None when it has neither)."""
    from c2fspace.reasoning.symbolic.colours import name_families, pixel_families

    said = _said_colour(obj)
    attr = name_families(" ".join(tokenize(said))) if said else None
    if not obj.area:
        return None if attr is None else np.asarray(attr)
    pix = pixel_families(scene.image[obj.mask])
    if attr is None:
        return pix
    return ATTRIBUTE_WEIGHT * np.asarray(attr) + (1.0 - ATTRIBUTE_WEIGHT) * pix


def object_colour(scene: Scene, obj: SceneObject) -> str | None:
    """The object's canonical colour: its ``color`` attribute, else the colour family
    most of its pixels belong to."""
    from c2fspace.reasoning.symbolic.colours import FAMILIES, pixel_families

    said = _said_colour(obj)
    if said is not None:
        return said
    if not obj.area:
        return None
    return FAMILIES[int(np.argmax(pixel_families(scene.image[obj.mask])))]
