"""Write the three household scenes of fresh batch R (``data/fresh_scenes/scene-h00*``).

Batch R (``data/fresh_sentences_r.txt``) tests the instruction parser on everyday
objects a robotics user has on a table, drawn here as simple top-down shapes with
plausible colours and labelled as a perception model or a detection dataset would
label them ("coffee mug", "computer mouse", "remote control", "soda can" ...):

- ``scene-h001``: a kitchen table, ten objects, no colour attributes (colour words
  must be read from the pixels): a wicker basket with a small green apple in it, a
  big red apple, a banana, an orange, a cutting board, a knife, a fork and a spoon in
  a row, and a blue coffee mug;
- ``scene-h002``: an office desk, ten objects, *with* colour attributes: a desk tray
  with a smartphone in it, a laptop, a computer mouse, three pens in a row (blue, red,
  black), a stapler, a notebook and a green coffee mug;
- ``scene-h003``: a living-room table, ten objects, no colour attributes: an open
  cardboard box with a toy car in it, a remote control, a potted plant, a big blue
  book and a small red book, a red and a green soda can lying on their sides, a water
  bottle lying down and a rubik's cube.

The container of each scene (basket, tray, box) has ``{"container": true}``. Every
scene carries a workspace mask (the table, inside a floor border), as in
``write_fresh_scenes.py``. Where an object lies in the container, the container's
mask is its own pixels only (the label image gives the later object the overlap).
Pixels (x, y), origin top-left, y down.

    PYTHONPATH=src python tests/reasoning/write_household_scenes.py
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from c2fspace.core.scene import Scene, SceneObject, save_scene

OUT = Path(__file__).parent / "data" / "fresh_scenes"
H, W = 480, 640
MARGIN = (40, 30)  # floor border, x and y, pixels
TABLE_RGB = (176, 150, 118)

# --------------------------------------------------------------------------- shapes
# Each drawer paints RGB into ``img`` and returns the bool mask of what it painted.


def _blank() -> np.ndarray:
    return np.zeros((H, W), np.uint8)


def _rot_rect(mask: np.ndarray, c, size, angle: float, value: int = 1) -> None:
    pts = cv2.boxPoints(((float(c[0]), float(c[1])), (float(size[0]), float(size[1])), angle))
    cv2.fillPoly(mask, [np.round(pts).astype(np.int32)], value)


def _rounded_rect(mask: np.ndarray, c, size, r: int, angle: float = 0.0) -> None:
    """A rounded rectangle (w, h) centred at c, rotated by angle degrees."""
    w, h = size
    tmp = np.zeros((int(h + 2 * r + 8), int(w + 2 * r + 8)), np.uint8)
    ox, oy = r + 4, r + 4
    cv2.rectangle(tmp, (ox + r, oy), (ox + w - r, oy + h), 1, -1)
    cv2.rectangle(tmp, (ox, oy + r), (ox + w, oy + h - r), 1, -1)
    for cx, cy in (
        (ox + r, oy + r),
        (ox + w - r, oy + r),
        (ox + r, oy + h - r),
        (ox + w - r, oy + h - r),
    ):
        cv2.circle(tmp, (cx, cy), r, 1, -1)
    ch, cw = tmp.shape
    m = cv2.getRotationMatrix2D((ox + w / 2, oy + h / 2), -angle, 1.0)
    m[0, 2] += c[0] - (ox + w / 2)
    m[1, 2] += c[1] - (oy + h / 2)
    warped = cv2.warpAffine(tmp, m, (W, H), flags=cv2.INTER_NEAREST)
    mask |= warped


def _paint(img: np.ndarray, m: np.ndarray, rgb) -> None:
    img[m.astype(bool)] = rgb


def _shade(img: np.ndarray, m: np.ndarray, rgb, rng, amount: int = 10) -> None:
    """Paint with a little per-pixel noise, like a photo."""
    sel = m.astype(bool)
    base = np.array(rgb, np.int16)
    noise = rng.integers(-amount, amount + 1, size=(int(sel.sum()), 1), dtype=np.int16)
    img[sel] = np.clip(base[None, :] + noise, 0, 255).astype(np.uint8)


def apple(img, rng, c, r, rgb):
    m = _blank()
    cv2.circle(m, c, r, 1, -1)
    _shade(img, m, rgb, rng, 8)
    hl = _blank()
    cv2.circle(hl, (c[0] - r // 3, c[1] - r // 3), max(3, r // 4), 1, -1)
    hl &= m
    light = tuple(min(255, v + 60) for v in rgb)
    _paint(img, hl, light)
    # stem and leaf
    stem = _blank()
    cv2.line(stem, (c[0], c[1] - 2), (c[0] + 2, c[1] - r // 2), 1, 3)
    _paint(img, stem, (90, 60, 30))
    leaf = _blank()
    cv2.ellipse(
        leaf, (c[0] + r // 3, c[1] - r // 2), (max(4, r // 4), max(2, r // 8)), -30, 0, 360, 1, -1
    )
    _paint(img, leaf, (60, 140, 40))
    return (m | stem | leaf).astype(bool)


def banana(img, rng, c, axes, angle):
    m = _blank()
    cv2.ellipse(m, c, axes, angle, 200, 340, 1, 18)
    _shade(img, m, (235, 205, 55), rng, 8)
    inner = _blank()
    cv2.ellipse(inner, c, (axes[0] - 5, axes[1] - 5), angle, 205, 335, 1, 3)
    _paint(img, inner & m, (210, 180, 40))
    tips = _blank()
    for a in (200, 340):
        t = np.deg2rad(a)
        ca, sa = np.cos(np.deg2rad(angle)), np.sin(np.deg2rad(angle))
        x = axes[0] * np.cos(t)
        y = axes[1] * np.sin(t)
        px = int(round(c[0] + x * ca - y * sa))
        py = int(round(c[1] + x * sa + y * ca))
        cv2.circle(tips, (px, py), 6, 1, -1)
    tips &= m
    _paint(img, tips, (95, 70, 30))
    return m.astype(bool)


def orange(img, rng, c, r):
    m = _blank()
    cv2.circle(m, c, r, 1, -1)
    _shade(img, m, (240, 140, 25), rng, 12)
    dot = _blank()
    cv2.circle(dot, (c[0] + 3, c[1] - 2), 3, 1, -1)
    _paint(img, dot, (120, 110, 40))
    return m.astype(bool)


def cutting_board(img, rng, c, size):
    m = _blank()
    _rounded_rect(m, c, size, 14)
    _shade(img, m, (212, 168, 112), rng, 6)
    # wood grain
    x0, x1 = c[0] - size[0] // 2 + 10, c[0] + size[0] // 2 - 10
    for k in range(-3, 4):
        y = c[1] + k * (size[1] // 8)
        line = _blank()
        cv2.line(line, (x0, y), (x1, y + 2), 1, 1)
        _paint(img, line & m, (190, 145, 95))
    hole = _blank()
    cv2.ellipse(hole, (c[0] + size[0] // 2 - 22, c[1]), (6, 14), 0, 0, 360, 1, -1)
    _paint(img, hole, (150, 115, 75))
    return m.astype(bool)


def knife(img, rng, c, length, angle):
    """Vertical-ish knife centred at c: handle at the bottom, blade at the top."""
    m_blade = _blank()
    a = np.deg2rad(angle)
    d = np.array([np.sin(a), -np.cos(a)])  # up the blade
    n = np.array([np.cos(a), np.sin(a)])
    cc = np.array(c, float)
    tip = cc + d * length * 0.5
    heel = cc - d * length * 0.02
    pts = np.array([heel - n * 7, heel + n * 7, tip - n * 1 + d * 0, tip - n * 6 - d * 12], float)
    cv2.fillPoly(m_blade, [np.round(pts).astype(np.int32)], 1)
    _shade(img, m_blade, (200, 203, 208), rng, 5)
    m_handle = _blank()
    hc = cc - d * length * 0.27
    _rot_rect(m_handle, hc, (12, length * 0.46), angle)
    _shade(img, m_handle, (35, 30, 28), rng, 5)
    return (m_blade | m_handle).astype(bool)


def fork(img, rng, c, length, angle):
    a = np.deg2rad(angle)
    d = np.array([np.sin(a), -np.cos(a)])
    n = np.array([np.cos(a), np.sin(a)])
    cc = np.array(c, float)
    m = _blank()
    _rot_rect(m, cc - d * length * 0.15, (7, length * 0.7), angle)  # handle
    head = cc + d * length * 0.27
    _rot_rect(m, head, (22, 16), angle)
    for k in (-9, -3, 3, 9):
        p0 = head + n * k
        p1 = p0 + d * length * 0.23
        cv2.line(m, tuple(np.round(p0).astype(int)), tuple(np.round(p1).astype(int)), 1, 3)
    _shade(img, m, (190, 193, 198), rng, 6)
    return m.astype(bool)


def spoon(img, rng, c, length, angle):
    a = np.deg2rad(angle)
    d = np.array([np.sin(a), -np.cos(a)])
    cc = np.array(c, float)
    m = _blank()
    _rot_rect(m, cc - d * length * 0.12, (8, length * 0.72), angle)
    bowl = cc + d * length * 0.33
    cv2.ellipse(m, tuple(np.round(bowl).astype(int)), (13, 22), angle, 0, 360, 1, -1)
    _shade(img, m, (192, 195, 200), rng, 6)
    inner = _blank()
    cv2.ellipse(inner, tuple(np.round(bowl).astype(int)), (8, 15), angle, 0, 360, 1, -1)
    _paint(img, inner, (165, 168, 175))
    return m.astype(bool)


def mug(img, rng, c, r, rgb):
    m = _blank()
    cv2.circle(m, c, r, 1, -1)
    handle = _blank()
    cv2.ellipse(handle, (c[0] + r, c[1]), (r // 2, r // 3), 0, -90, 90, 1, 7)
    m |= handle
    _shade(img, m, rgb, rng, 6)
    coffee = _blank()
    cv2.circle(coffee, c, r - 11, 1, -1)
    _shade(img, coffee, (95, 58, 32), rng, 4)
    return m.astype(bool)


def basket(img, rng, c, size):
    m = _blank()
    _rounded_rect(m, c, size, 22)
    _shade(img, m, (150, 98, 48), rng, 6)
    inner = _blank()
    _rounded_rect(inner, c, (size[0] - 22, size[1] - 22), 16)
    _shade(img, inner, (178, 125, 68), rng, 6)
    # weave
    x0, y0 = c[0] - size[0] // 2, c[1] - size[1] // 2
    for x in range(x0 + 8, x0 + size[0], 12):
        line = _blank()
        cv2.line(line, (x, y0), (x, y0 + size[1]), 1, 1)
        _paint(img, line & inner, (140, 92, 45))
    for y in range(y0 + 8, y0 + size[1], 12):
        line = _blank()
        cv2.line(line, (x0, y), (x0 + size[0], y), 1, 1)
        _paint(img, line & inner, (140, 92, 45))
    return m.astype(bool)


def tray(img, rng, c, size, rgb):
    m = _blank()
    _rounded_rect(m, c, size, 8)
    _shade(img, m, tuple(min(255, v + 35) for v in rgb), rng, 4)
    inner = _blank()
    _rounded_rect(inner, c, (size[0] - 16, size[1] - 16), 5)
    _shade(img, inner, rgb, rng, 4)
    return m.astype(bool)


def laptop(img, rng, c, size):
    w, h = size
    m = _blank()
    _rounded_rect(m, c, (w, h), 8)
    _shade(img, m, (192, 193, 198), rng, 4)
    # screen lid seen edge-on beyond the hinge (top of the picture)
    lid = _blank()
    cv2.rectangle(
        lid, (c[0] - w // 2 + 4, c[1] - h // 2 - 14), (c[0] + w // 2 - 4, c[1] - h // 2), 1, -1
    )
    _shade(img, lid, (70, 72, 78), rng, 3)
    m |= lid
    kb = _blank()
    kx0, ky0 = c[0] - w // 2 + 16, c[1] - h // 2 + 14
    kx1, ky1 = c[0] + w // 2 - 16, c[1] + h // 10
    cv2.rectangle(kb, (kx0, ky0), (kx1, ky1), 1, -1)
    _paint(img, kb, (60, 60, 66))
    for y in range(ky0 + 4, ky1 - 6, 11):
        for x in range(kx0 + 4, kx1 - 8, 13):
            cv2.rectangle(img, (x, y), (x + 9, y + 7), (95, 95, 102), -1)
    pad = _blank()
    cv2.rectangle(pad, (c[0] - 30, ky1 + 10), (c[0] + 30, c[1] + h // 2 - 10), 1, -1)
    _paint(img, pad, (170, 171, 176))
    return m.astype(bool)


def computer_mouse(img, rng, c, axes, rgb):
    m = _blank()
    cv2.ellipse(m, c, axes, 0, 0, 360, 1, -1)
    _shade(img, m, rgb, rng, 4)
    cv2.line(img, (c[0], c[1] - axes[1] + 2), (c[0], c[1] - axes[1] // 4), (120, 120, 125), 2)
    cv2.ellipse(img, (c[0], c[1] - axes[1] // 2), (3, 5), 0, 0, 360, (110, 110, 115), -1)
    return m.astype(bool)


def pen(img, rng, c, length, angle, rgb):
    a = np.deg2rad(angle)
    d = np.array([np.sin(a), -np.cos(a)])
    cc = np.array(c, float)
    m = _blank()
    _rot_rect(m, cc, (9, length), angle)
    _shade(img, m, (235, 235, 238), rng, 3)  # white barrel
    cap = _blank()
    _rot_rect(cap, cc + d * length * 0.32, (11, length * 0.38), angle)
    _shade(img, cap, rgb, rng, 4)
    clip = _blank()
    _rot_rect(clip, cc + d * length * 0.3, (3, length * 0.28), angle)
    _paint(img, clip & cap, tuple(max(0, v - 40) for v in rgb))
    ink = _blank()
    tip = cc - d * length * 0.5
    cv2.circle(ink, tuple(np.round(tip).astype(int)), 4, 1, -1)
    _paint(img, ink, rgb)
    body = _blank()
    _rot_rect(body, cc - d * length * 0.12, (9, length * 0.6), angle)
    _shade(img, body & m, rgb, rng, 4)
    return (m | cap | ink).astype(bool)


def stapler(img, rng, c, size, angle):
    m = _blank()
    _rounded_rect(m, c, size, 12, angle)
    _shade(img, m, (30, 30, 34), rng, 4)
    strip = _blank()
    _rounded_rect(strip, c, (size[0] - 30, 8), 3, angle)
    _paint(img, strip, (170, 172, 178))
    return m.astype(bool)


def notebook(img, rng, c, size, rgb):
    m = _blank()
    _rounded_rect(m, c, size, 4)
    _shade(img, m, rgb, rng, 5)
    x0 = c[0] - size[0] // 2 + 8
    for y in range(c[1] - size[1] // 2 + 10, c[1] + size[1] // 2 - 6, 12):
        cv2.circle(img, (x0, y), 3, (50, 50, 55), -1)
    lab = _blank()
    cv2.rectangle(
        lab, (c[0] - 20, c[1] - size[1] // 2 + 25), (c[0] + 35, c[1] - size[1] // 2 + 45), 1, -1
    )
    _paint(img, lab, (245, 245, 240))
    return m.astype(bool)


def smartphone(img, rng, c, size, angle):
    m = _blank()
    _rounded_rect(m, c, size, 7, angle)
    _shade(img, m, (22, 22, 26), rng, 3)
    scr = _blank()
    _rounded_rect(scr, c, (size[0] - 8, size[1] - 16), 3, angle)
    _paint(img, scr, (40, 52, 70))
    return m.astype(bool)


def cardboard_box(img, rng, c, size):
    m = _blank()
    cv2.rectangle(
        m,
        (c[0] - size[0] // 2, c[1] - size[1] // 2),
        (c[0] + size[0] // 2, c[1] + size[1] // 2),
        1,
        -1,
    )
    _shade(img, m, (196, 150, 96), rng, 6)
    inner = _blank()
    cv2.rectangle(
        inner,
        (c[0] - size[0] // 2 + 10, c[1] - size[1] // 2 + 10),
        (c[0] + size[0] // 2 - 10, c[1] + size[1] // 2 - 10),
        1,
        -1,
    )
    _shade(img, inner, (140, 100, 58), rng, 5)
    return m.astype(bool)


def remote_control(img, rng, c, size, angle):
    m = _blank()
    _rounded_rect(m, c, size, 12, angle)
    _shade(img, m, (38, 38, 42), rng, 3)
    a = np.deg2rad(angle)
    d = np.array([np.cos(a), np.sin(a)])  # along the long side (size[0])
    n = np.array([-np.sin(a), np.cos(a)])
    cc = np.array(c, float)
    red = cc + d * size[0] * 0.38
    cv2.circle(img, tuple(np.round(red).astype(int)), 5, (200, 40, 40), -1)
    for i in range(4):
        for j in (-1, 1):
            p = cc + d * (size[0] * 0.2 - i * 16) + n * j * 7
            cv2.circle(img, tuple(np.round(p).astype(int)), 3, (120, 120, 128), -1)
    return m.astype(bool)


def potted_plant(img, rng, c, r):
    m = _blank()
    cv2.circle(m, c, r, 1, -1)
    _shade(img, m, (160, 85, 55), rng, 5)  # terracotta rim
    soil = _blank()
    cv2.circle(soil, c, r - 7, 1, -1)
    _paint(img, soil, (80, 55, 35))
    leaves = _blank()
    for k in range(7):
        t = 2 * np.pi * k / 7 + 0.3
        p = (int(c[0] + np.cos(t) * r * 0.75), int(c[1] + np.sin(t) * r * 0.75))
        cv2.ellipse(leaves, p, (int(r * 0.55), int(r * 0.22)), np.rad2deg(t), 0, 360, 1, -1)
    _shade(img, leaves, (55, 140, 55), rng, 14)
    for k in range(7):
        t = 2 * np.pi * k / 7 + 0.3
        p0 = (c[0], c[1])
        p1 = (int(c[0] + np.cos(t) * r * 1.1), int(c[1] + np.sin(t) * r * 1.1))
        cv2.line(img, p0, p1, (40, 105, 40), 1)
    return (m | leaves).astype(bool)


def book(img, rng, c, size, angle, rgb):
    m = _blank()
    _rounded_rect(m, c, size, 3, angle)
    _shade(img, m, rgb, rng, 5)
    a = np.deg2rad(angle)
    d = np.array([np.cos(a), np.sin(a)])
    cc = np.array(c, float)
    spine = _blank()
    _rot_rect(spine, cc - d * (size[0] / 2 - 7), (12, size[1] - 2), angle)
    _paint(img, spine & m, tuple(max(0, v - 45) for v in rgb))
    title = _blank()
    _rot_rect(title, cc + d * 6, (size[0] * 0.5, 10), angle)
    _paint(img, title, (235, 225, 190))
    return m.astype(bool)


def soda_can(img, rng, c, size, angle, rgb):
    """A can lying on its side: a coloured body with silver rims at both ends."""
    m = _blank()
    _rounded_rect(m, c, size, 5, angle)
    _shade(img, m, (190, 192, 198), rng, 4)
    body = _blank()
    _rot_rect(body, c, (size[0] - 4, size[1] - 16), angle)
    _shade(img, body & m, rgb, rng, 6)
    stripe = _blank()
    _rot_rect(stripe, c, (6, size[1] - 22), angle)
    _paint(img, stripe & body, (240, 240, 240))
    return m.astype(bool)


def water_bottle(img, rng, c, size, angle):
    m = _blank()
    _rounded_rect(m, c, size, 14, angle)
    _shade(img, m, (165, 205, 232), rng, 5)
    a = np.deg2rad(angle)
    d = np.array([np.cos(a), np.sin(a)])
    cc = np.array(c, float)
    neck = cc + d * (size[0] / 2 + 6)
    cap = _blank()
    _rot_rect(cap, neck, (14, 20), angle)
    _shade(img, cap, (30, 80, 170), rng, 4)
    label = _blank()
    _rot_rect(label, cc - d * 6, (size[0] * 0.35, size[1] - 2), angle)
    _paint(img, label & m, (60, 120, 200))
    return (m | cap).astype(bool)


def toy_car(img, rng, c, size, angle):
    m = _blank()
    a = np.deg2rad(angle)
    d = np.array([np.cos(a), np.sin(a)])
    n = np.array([-np.sin(a), np.cos(a)])
    cc = np.array(c, float)
    for sx in (-0.3, 0.3):
        for sy in (-1, 1):
            p = cc + d * size[0] * sx + n * sy * (size[1] / 2)
            _rot_rect(m, p, (14, 8), angle)
    wheels = m.copy()
    _paint(img, wheels, (20, 20, 20))
    body = _blank()
    _rounded_rect(body, c, (size[0], size[1] - 4), 8, angle)
    _shade(img, body, (240, 200, 30), rng, 5)
    win = _blank()
    _rot_rect(win, cc + d * 4, (size[0] * 0.35, size[1] - 14), angle)
    _paint(img, win, (90, 150, 210))
    return (m | body).astype(bool)


def rubiks_cube(img, rng, c, side):
    m = _blank()
    cv2.rectangle(
        m, (c[0] - side // 2, c[1] - side // 2), (c[0] + side // 2, c[1] + side // 2), 1, -1
    )
    _paint(img, m, (15, 15, 15))
    colours = [
        (200, 20, 30),
        (30, 160, 60),
        (30, 70, 200),
        (245, 215, 30),
        (245, 245, 245),
        (245, 120, 20),
    ]
    cell = side / 3
    for i in range(3):
        for j in range(3):
            col = colours[int(rng.integers(0, len(colours)))]
            x0 = int(c[0] - side / 2 + j * cell + 2)
            y0 = int(c[1] - side / 2 + i * cell + 2)
            cv2.rectangle(img, (x0, y0), (int(x0 + cell - 4), int(y0 + cell - 4)), col, -1)
    return m.astype(bool)


# --------------------------------------------------------------------------- scenes


def _table(rng) -> tuple[np.ndarray, np.ndarray]:
    img = np.empty((H, W, 3), np.uint8)
    img[:] = (60, 60, 70)
    mx, my = MARGIN
    table = np.zeros((H, W), bool)
    table[my : H - my, mx : W - mx] = True
    _shade(img, table, TABLE_RGB, rng, 4)
    cv2.rectangle(img, (mx, my), (W - mx - 1, H - my - 1), (90, 70, 50), 2)
    return img, table


def _scene(items, table, img, with_colour: bool) -> Scene:
    """items: (label, colour, container, mask) in drawing order = id order."""
    objects = []
    for i, (label, colour, container, mask) in enumerate(items):
        attrs: dict = {}
        if with_colour and colour:
            attrs["color"] = colour
        if container:
            attrs["container"] = True
        objects.append(SceneObject(mask=mask & table, label=label, attributes=attrs, id=i + 1))
    return Scene(image=img, objects=objects, workspace=table)


def h001() -> Scene:
    """Kitchen table (no colour attributes)."""
    rng = np.random.default_rng(101)
    img, table = _table(rng)
    items = []
    items.append(("basket", "brown", True, basket(img, rng, (150, 135), (180, 120))))  # 1
    items.append(("apple", "red", False, apple(img, rng, (335, 110), 30, (200, 28, 35))))  # 2
    items.append(
        ("apple", "green", False, apple(img, rng, (185, 140), 20, (125, 190, 55)))
    )  # 3 in basket
    items.append(("banana", "yellow", False, banana(img, rng, (480, 150), (70, 48), 0)))  # 4
    items.append(("orange", "orange", False, orange(img, rng, (545, 265), 26)))  # 5
    items.append(
        ("cutting board", "brown", False, cutting_board(img, rng, (345, 300), (180, 110)))
    )  # 6
    items.append(("knife", "silver", False, knife(img, rng, (85, 345), 150, 0)))  # 7
    items.append(("fork", "silver", False, fork(img, rng, (128, 345), 140, 0)))  # 8
    items.append(("spoon", "silver", False, spoon(img, rng, (170, 345), 140, 0)))  # 9
    items.append(("coffee mug", "blue", False, mug(img, rng, (520, 395), 30, (40, 90, 185))))  # 10
    return _scene(items, table, img, with_colour=False)


def h002() -> Scene:
    """Office desk (with colour attributes)."""
    rng = np.random.default_rng(202)
    img, table = _table(rng)
    items = []
    items.append(("tray", "gray", True, tray(img, rng, (510, 140), (160, 120), (70, 72, 78))))  # 1
    items.append(("laptop", "silver", False, laptop(img, rng, (200, 145), (220, 140))))  # 2
    items.append(
        (
            "computer mouse",
            "white",
            False,
            computer_mouse(img, rng, (370, 175), (17, 27), (236, 236, 236)),
        )
    )  # 3
    items.append(("pen", "blue", False, pen(img, rng, (100, 355), 105, 4, (30, 60, 200))))  # 4
    items.append(("pen", "red", False, pen(img, rng, (145, 360), 105, -3, (210, 30, 30))))  # 5
    items.append(("pen", "black", False, pen(img, rng, (190, 352), 105, 6, (25, 25, 25))))  # 6
    items.append(("stapler", "black", False, stapler(img, rng, (320, 375), (115, 34), 0)))  # 7
    items.append(
        ("notebook", "yellow", False, notebook(img, rng, (495, 345), (125, 150), (240, 200, 45)))
    )  # 8
    items.append(
        ("smartphone", "black", False, smartphone(img, rng, (505, 142), (46, 88), 12))
    )  # 9 in tray
    items.append(("coffee mug", "green", False, mug(img, rng, (355, 275), 27, (45, 150, 70))))  # 10
    return _scene(items, table, img, with_colour=True)


def h003() -> Scene:
    """Living-room table (no colour attributes)."""
    rng = np.random.default_rng(303)
    img, table = _table(rng)
    items = []
    items.append(("box", "brown", True, cardboard_box(img, rng, (150, 355), (170, 130))))  # 1
    items.append(
        ("remote control", "black", False, remote_control(img, rng, (340, 395), (135, 36), -4))
    )  # 2
    items.append(("potted plant", "green", False, potted_plant(img, rng, (520, 115), 45)))  # 3
    items.append(
        ("book", "blue", False, book(img, rng, (150, 135), (135, 170), 0, (40, 70, 165)))
    )  # 4
    items.append(
        ("book", "red", False, book(img, rng, (325, 120), (90, 120), 8, (175, 30, 40)))
    )  # 5
    items.append(
        ("soda can", "red", False, soda_can(img, rng, (445, 265), (40, 76), 0, (205, 25, 30)))
    )  # 6
    items.append(
        ("soda can", "green", False, soda_can(img, rng, (540, 275), (40, 76), 10, (35, 150, 60)))
    )  # 7
    items.append(
        ("water bottle", "blue", False, water_bottle(img, rng, (310, 270), (130, 40), 0))
    )  # 8
    items.append(
        ("toy car", "yellow", False, toy_car(img, rng, (140, 350), (70, 40), 20))
    )  # 9 in box
    items.append(("rubik's cube", None, False, rubiks_cube(img, rng, (525, 395), 54)))  # 10
    return _scene(items, table, img, with_colour=False)


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, build in (("scene-h001", h001), ("scene-h002", h002), ("scene-h003", h003)):
        save_scene(build(), OUT, name)
    print(f"wrote scene-h001, scene-h002, scene-h003 to {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
