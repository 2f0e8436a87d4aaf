"""Colour names grounded in pixels: the CSS4 and XKCD named-colour tables, CIELAB.

:func:`colour_phrases` is the phrase table of every colour name the parser reads:
the lexicon's basic words (:data:`~.lexicon.COLOURS`, "grey" → "gray") and every name
of matplotlib's ``CSS4_COLORS`` and ``XKCD_COLORS`` (about 1,100, many multi-word
shade names: "dusty rose", "light sky blue"), each read to the name itself.
:func:`colour_lab` gives a name's CIELAB coordinates (XKCD's sRGB for a name in both
tables, since those come from people naming colours; the benchmark palette for the
basic words) and :func:`colour_distance` the CIEDE2000 difference between a name and
measured RGB colours, so that an object is matched to a colour word by what it looks
like in the image.

Colour *families* (:data:`FAMILIES`: the basic colour words) come from the same
tables: every XKCD name whose last word is a family's head (``colour_families`` in
``words.json``: "dusty blue", "greyish blue" and "navy blue" are blue, "dark teal" is
cyan), plus a neutral axis (black, gray, white by lightness), is a labelled sample of
how people name colours. :func:`families_of_rgb` reads a colour's family as a soft vote
of its :data:`FAMILY_NEIGHBOURS` nearest labelled names by CIEDE2000, so a greyish
blue (78, 121, 167) is blue and a mauve (176, 122, 161) mostly purple, where the
nearest basic prototype alone would call them gray and pink. :func:`name_families`
is a colour word's family (the word itself for a basic word, its head word's family,
else the vote of its own colour) and :func:`pixel_families` an object's, from the
colours of its pixels.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from c2fspace.reasoning.symbolic.lexicon import COLOURS, tokenize
from c2fspace.reasoning.symbolic.words import word_map

__all__ = [
    "FAMILIES",
    "families_of_rgb",
    "name_families",
    "is_colour_word",
    "pixel_families",
    "colour_phrases",
    "colour_lab",
    "colour_distance",
    "name_rgb",
    "rgb_to_lab",
    "BASIC_RGB",
]

#: sRGB (0-255) of the basic colour words, as the benchmark's scenes paint them.
BASIC_RGB: dict[str, tuple[int, int, int]] = {
    "red": (200, 30, 30),
    "green": (40, 160, 50),
    "blue": (30, 60, 200),
    "yellow": (230, 210, 30),
    "orange": (240, 130, 20),
    "purple": (130, 40, 160),
    "pink": (240, 130, 180),
    "cyan": (30, 200, 210),
    "magenta": (210, 40, 200),
    "brown": (130, 80, 40),
    "black": (20, 20, 20),
    "white": (240, 240, 240),
    "gray": (128, 128, 128),
}


@cache
def _named_rgb() -> dict[str, tuple[float, float, float]]:
    """Colour name (tokens joined by spaces) → sRGB in [0, 1]; XKCD wins over CSS4."""
    from matplotlib.colors import CSS4_COLORS, XKCD_COLORS, to_rgb

    out: dict[str, tuple[float, float, float]] = {}
    for name, hexv in CSS4_COLORS.items():
        out[" ".join(tokenize(name))] = to_rgb(hexv)
    for name, hexv in XKCD_COLORS.items():
        key = " ".join(tokenize(name.removeprefix("xkcd:")))
        if key and ("/" not in name or key not in out):
            out[key] = to_rgb(hexv)
    for name, rgb in BASIC_RGB.items():
        out[name] = tuple(c / 255.0 for c in rgb)  # type: ignore[assignment]
    return out


@cache
def colour_phrases() -> dict[tuple[str, ...], object]:
    """Phrase table: colour name tokens → the colour the reference records."""
    table: dict[tuple[str, ...], object] = {}
    for name in _named_rgb():
        table[tuple(name.split())] = name
    for word, canon in COLOURS.items():
        table[(word,)] = canon
    return table


def rgb_to_lab(rgb: np.ndarray) -> np.ndarray:
    """float (..., 3) sRGB in [0, 255] → CIELAB (..., 3) (D65)."""
    from skimage.color import rgb2lab

    arr = np.asarray(rgb, dtype=np.float64).reshape(-1, 1, 3) / 255.0
    return rgb2lab(np.clip(arr, 0.0, 1.0)).reshape(np.shape(rgb))


def name_rgb(name: str) -> np.ndarray | None:
    """sRGB (3,) in [0, 255] of a colour name (or a basic synonym), or None."""
    rgb = _named_rgb().get(name)
    if rgb is None:
        canon = COLOURS.get(name)
        rgb = _named_rgb().get(canon) if canon else None
    return None if rgb is None else np.asarray(rgb, dtype=np.float64) * 255.0


@cache
def colour_lab(name: str) -> tuple[float, float, float] | None:
    """CIELAB of a colour name, or None for a name no table has."""
    rgb = name_rgb(name)
    if rgb is None:
        return None
    lab = rgb_to_lab(rgb)
    return float(lab[0]), float(lab[1]), float(lab[2])


def colour_distance(name: str, rgb: np.ndarray) -> np.ndarray:
    """CIEDE2000 difference between colour ``name`` and sRGB colours ``rgb`` (N, 3) in
    [0, 255]: float (N,), inf for a name no table has."""
    from skimage.color import deltaE_ciede2000

    rgb = np.asarray(rgb, dtype=np.float64).reshape(-1, 3)
    lab = colour_lab(name)
    if lab is None:
        return np.full(len(rgb), np.inf)
    return deltaE_ciede2000(np.broadcast_to(np.asarray(lab), rgb.shape), rgb_to_lab(rgb))


# ----------------------------------------------------------------------------- families

#: The colour families a colour word or an object's pixels belong to: the basic words
#: but magenta, which people name as a pink or a purple (its own word reads as the vote
#: of its colour).
FAMILIES: tuple[str, ...] = tuple(b for b in BASIC_RGB if b != "magenta")
#: head word of a colour name → its family ("teal" → cyan, "grey" → gray)
FAMILY_HEADS: dict[str, str] = word_map("colour_families")
#: how many labelled names vote on a colour's family, and how fast (CIEDE2000) a vote
#: fades with distance beyond the nearest one's
FAMILY_NEIGHBOURS = 7
FAMILY_FADE_DE = 4.0
#: the neutral axis (a* = b* = 0) is labelled black below this L*, white above the next
NEUTRAL_BLACK_L = 25.0
NEUTRAL_WHITE_L = 80.0


@cache
def _family_samples() -> tuple[np.ndarray, np.ndarray]:
    """The labelled samples: CIELAB (N, 3) and family index (N,) of every XKCD name
    whose last word heads a family, and of the neutral axis every 2 L*."""
    from matplotlib.colors import XKCD_COLORS, to_rgb
    from skimage.color import rgb2lab

    rgbs, fams = [], []
    for name, hexv in XKCD_COLORS.items():
        toks = tokenize(name.removeprefix("xkcd:"))
        fam = FAMILY_HEADS.get(toks[-1]) if toks else None
        if fam in FAMILIES:
            rgbs.append(to_rgb(hexv))
            fams.append(FAMILIES.index(fam))
    lab = rgb2lab(np.asarray(rgbs, dtype=np.float64).reshape(-1, 1, 3)).reshape(-1, 3)
    light = np.arange(0.0, 100.1, 2.0)
    neutral = np.stack([light, np.zeros_like(light), np.zeros_like(light)], axis=1)
    nfam = np.where(
        light < NEUTRAL_BLACK_L, "black", np.where(light >= NEUTRAL_WHITE_L, "white", "gray")
    )
    lab = np.concatenate([lab, neutral])
    idx = np.concatenate([np.asarray(fams), [FAMILIES.index(f) for f in nfam]])
    return lab, idx.astype(np.int64)


def families_of_lab(lab: np.ndarray) -> np.ndarray:
    """float (N, len(FAMILIES)), rows summing to 1: the family vote of CIELAB colours (N, 3)."""
    from skimage.color import deltaE_ciede2000

    ref, idx = _family_samples()
    lab = np.asarray(lab, dtype=np.float64).reshape(-1, 3)
    d = deltaE_ciede2000(lab[:, None, :], ref[None, :, :])  # (N, M)
    k = min(FAMILY_NEIGHBOURS, d.shape[1])
    near = np.argpartition(d, k - 1, axis=1)[:, :k]
    dn = np.take_along_axis(d, near, axis=1)
    w = np.exp(-(dn - dn.min(axis=1, keepdims=True)) / FAMILY_FADE_DE)
    out = np.zeros((len(lab), len(FAMILIES)))
    np.add.at(out, (np.repeat(np.arange(len(lab)), k), idx[near].ravel()), w.ravel())
    return out / out.sum(axis=1, keepdims=True)


def families_of_rgb(rgb: np.ndarray) -> np.ndarray:
    """float (N, len(FAMILIES)): the family vote of sRGB colours (N, 3) in [0, 255]."""
    return families_of_lab(rgb_to_lab(np.asarray(rgb, dtype=np.float64).reshape(-1, 3)))


@cache
def name_families(name: str, by_colour: bool = False) -> tuple[float, ...] | None:
    """A colour word's family weights (len(FAMILIES)), or None for a word no table has:
    a basic word (or its synonym) is its own family; a name whose last word heads a
    family ("teal", "forest green", "dark teal") is that family; any other name
    ("mauve", "ochre"), or any name ``by_colour``, is the vote of its own colour."""
    canon = COLOURS.get(name, name)
    toks = name.split()
    head = FAMILY_HEADS.get(canon) or (FAMILY_HEADS.get(toks[-1]) if toks else None)
    if head in FAMILIES and not (by_colour and canon not in FAMILIES):
        out = np.zeros(len(FAMILIES))
        out[FAMILIES.index(head)] = 1.0
        return tuple(out)
    rgb = name_rgb(name)
    if rgb is None:
        return None
    return tuple(families_of_rgb(rgb)[0])


def is_colour_word(word: str) -> bool:
    """A colour word of the lexicon or of the named-colour table ("red", "teal")."""
    return word in COLOURS or name_families(word) is not None


#: pixels are binned to this many levels per channel before their families are read
_LEVELS = 16
_PIXEL_CACHE: dict[int, np.ndarray] = {}


def pixel_families(pixels: np.ndarray, max_pixels: int = 4000) -> np.ndarray:
    """float (len(FAMILIES),), summing to 1: the families of an object's pixels (sRGB
    (N, 3), uint8), each pixel voting with its bin's family (bins of 16 levels a
    channel, their families cached), weighted by its brightness (0.2 + max(R, G, B) / 255)
    so that shading weighs less than the lit paint."""
    px = np.asarray(pixels).reshape(-1, 3)
    if len(px) == 0:
        return np.full(len(FAMILIES), 1.0 / len(FAMILIES))
    if len(px) > max_pixels:
        px = px[np.linspace(0, len(px) - 1, max_pixels).astype(np.int64)]
    step = 256 // _LEVELS
    q = px.astype(np.int64) // step
    keys = (q[:, 0] * _LEVELS + q[:, 1]) * _LEVELS + q[:, 2]
    uniq, counts = np.unique(keys, return_counts=True)
    todo = [int(k) for k in uniq if int(k) not in _PIXEL_CACHE]
    if todo:
        arr = np.asarray(todo)
        centres = np.stack(
            [arr // (_LEVELS * _LEVELS), (arr // _LEVELS) % _LEVELS, arr % _LEVELS], axis=1
        )
        fams = families_of_rgb(centres * step + step / 2.0)
        for k, f in zip(todo, fams, strict=True):
            _PIXEL_CACHE[k] = f
    votes = np.stack([_PIXEL_CACHE[int(k)] for k in uniq])
    centres = np.stack(
        [uniq // (_LEVELS * _LEVELS), (uniq // _LEVELS) % _LEVELS, uniq % _LEVELS], axis=1
    )
    # a shaded pixel says less about the paint than a lit one (a bowl's dark rim)
    light = 0.2 + centres.max(axis=1) * step / 255.0
    out = (votes * (counts * light)[:, None]).sum(axis=0)
    return out / out.sum()
