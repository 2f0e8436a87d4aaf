"""Visual prompts: the grid overlay and the red region overlay the proposer and validators see.

Grid, as the paper specifies: black lines 1.4 px wide (at 100 DPI) every 100 pixels
of the original image whatever its size, tick values on both axes and the labels
"x axis" and "y axis". The tick labels are pixel coordinates of the *original*
image: white margins are added around the image for the ticks and labels, and the
image is pasted unscaled at ``(layout.offset_x, layout.offset_y)`` of the prompt,
so ``prompt[y + offset_y, x + offset_x] == image[y, x]`` and the line labelled
``k`` is drawn through the centre of original pixel column (or row) ``k``.

Frames: (x, y) pixels, origin top-left, y down; arrays indexed ``[y, x]``.
Rendering is matplotlib's Agg backend (the grid layer, cached per image size)
composited over the image with numpy, so the same inputs give the same bytes.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from c2fspace.core.digest import array_digest
from c2fspace.core.errors import GeometryError
from c2fspace.core.geometry import Ellipse, rasterise_ellipses

__all__ = [
    "GRID_STEP",
    "GRID_LINE_WIDTH_PX",
    "GRID_DPI",
    "GridLayout",
    "grid_layout",
    "draw_grid",
    "overlay_region",
    "make_visual_prompt",
    "image_digest",
    "PictureLimits",
    "fit_layout",
    "render_picture",
]

GRID_STEP = 100  # image pixels between grid lines, whatever the image size
GRID_LINE_WIDTH_PX = 1.4  # line width in pixels at GRID_DPI
GRID_DPI = 100
TICK_FONT_SIZE_PT = 9.0
LABEL_FONT_SIZE_PT = 10.0
# Margins (prompt pixels) that hold the tick values and axis labels.
MARGIN_LEFT = 64
MARGIN_BOTTOM = 48
MARGIN_TOP = 12
MARGIN_RIGHT = 20

# matplotlib's font cache is shared between figures: render one grid layer at a time
_RENDER_LOCK = threading.Lock()

REGION_RGB = (255, 0, 0)
REGION_FILL_ALPHA = 0.35
REGION_CONTOUR_PX = 2


@dataclass(frozen=True)
class GridLayout:
    """Where the original image sits inside a visual prompt.

    Attributes:
        height, width: the original image's size (H, W).
        offset_x, offset_y: prompt pixel of original pixel (0, 0).
        prompt_height, prompt_width: the visual prompt's size.
        step: image pixels between grid lines (0: no grid).
        scale_x, scale_y: prompt pixels per original pixel (1.0: pasted unscaled; a
            picture fitted to a model's size limit is smaller, see :func:`fit_layout`).
        label_stride: a tick value is written on every ``label_stride``-th line.
        font_px: tick-label font size in prompt pixels (the em height).
    """

    height: int
    width: int
    offset_x: int = 0
    offset_y: int = 0
    prompt_height: int = 0
    prompt_width: int = 0
    step: int = GRID_STEP
    scale_x: float = 1.0
    scale_y: float = 1.0
    label_stride: int = 1
    font_px: float = TICK_FONT_SIZE_PT * GRID_DPI / 72.0

    def __post_init__(self) -> None:
        if self.height <= 0 or self.width <= 0:
            raise GeometryError(f"image size must be positive, got {self.height}x{self.width}")
        if self.scale_x <= 0 or self.scale_y <= 0:
            raise GeometryError(
                f"picture scale must be positive, got {self.scale_x}, {self.scale_y}"
            )
        if self.prompt_height < self.image_height + self.offset_y:
            object.__setattr__(self, "prompt_height", self.image_height + self.offset_y)
        if self.prompt_width < self.image_width + self.offset_x:
            object.__setattr__(self, "prompt_width", self.image_width + self.offset_x)

    @property
    def image_width(self) -> int:
        """Width of the (possibly scaled) image inside the prompt, prompt pixels."""
        return max(1, round(self.width * self.scale_x))

    @property
    def image_height(self) -> int:
        """Height of the (possibly scaled) image inside the prompt, prompt pixels."""
        return max(1, round(self.height * self.scale_y))

    @property
    def has_grid(self) -> bool:
        return self.step > 0

    def ticks_x(self) -> list[int]:
        """Original-image x coordinates of the vertical grid lines."""
        return list(range(0, self.width, self.step)) if self.has_grid else []

    def ticks_y(self) -> list[int]:
        """Original-image y coordinates of the horizontal grid lines."""
        return list(range(0, self.height, self.step)) if self.has_grid else []

    def to_prompt(self, x: float, y: float) -> tuple[float, float]:
        """Original-image pixel ``(x, y)`` -> visual-prompt pixel.

        Pixel centres map to pixel centres: original ``x`` covers ``[x - 0.5, x + 0.5]``,
        which a resize by ``scale_x`` turns into ``[(x) * s, (x + 1) * s]`` in the prompt.
        """
        if self.scale_x == 1.0 and self.scale_y == 1.0:
            return x + self.offset_x, y + self.offset_y
        return (
            (x + 0.5) * self.scale_x - 0.5 + self.offset_x,
            (y + 0.5) * self.scale_y - 0.5 + self.offset_y,
        )

    def to_original(self, x: float, y: float) -> tuple[float, float]:
        """Visual-prompt pixel ``(x, y)`` -> original-image pixel (exact inverse)."""
        if self.scale_x == 1.0 and self.scale_y == 1.0:
            return x - self.offset_x, y - self.offset_y
        return (
            (x - self.offset_x + 0.5) / self.scale_x - 0.5,
            (y - self.offset_y + 0.5) / self.scale_y - 0.5,
        )

    def to_dict(self) -> dict[str, int | float]:
        return {
            "height": self.height,
            "width": self.width,
            "offset_x": self.offset_x,
            "offset_y": self.offset_y,
            "prompt_height": self.prompt_height,
            "prompt_width": self.prompt_width,
            "step": self.step,
            "scale_x": round(self.scale_x, 6),
            "scale_y": round(self.scale_y, 6),
            "label_stride": self.label_stride,
            "font_px": round(self.font_px, 2),
        }


def grid_layout(shape: tuple[int, int] | Iterable[int], use_grid: bool = True) -> GridLayout:
    """The layout of the visual prompt for an image of ``shape`` (H, W, ...).

    A pure function of the size, so a backend can recompute the layout of the
    prompt it was given. Without the grid, the prompt is the image itself.
    """
    h, w = (int(v) for v in tuple(shape)[:2])
    if not use_grid:
        return GridLayout(h, w, 0, 0, h, w, step=0)
    return GridLayout(
        h,
        w,
        offset_x=MARGIN_LEFT,
        offset_y=MARGIN_TOP,
        prompt_height=MARGIN_TOP + h + MARGIN_BOTTOM,
        prompt_width=MARGIN_LEFT + w + MARGIN_RIGHT,
        step=GRID_STEP,
    )


def make_visual_prompt(
    image: np.ndarray,
    region: np.ndarray | Iterable[Ellipse] | None = None,
    use_grid: bool = True,
) -> tuple[np.ndarray, GridLayout]:
    """The visual prompt: ``image`` with ``region`` in red (if given), then the grid on top.

    Args:
        image: uint8 (H, W, 3) RGB.
        region: a bool (H, W) mask or ellipses in image pixels, or None (round 0).
        use_grid: draw the grid (False: the ablation without a grid; no margins).

    Returns:
        ``(prompt, layout)``: uint8 (H', W', 3) and where the image sits in it.
    """
    _check_image(image)
    canvas = image
    if region is not None:
        mask = region if isinstance(region, np.ndarray) else _ellipse_mask(region, image.shape)
        canvas = overlay_region(image, mask)
    if not use_grid:
        return canvas.copy(), grid_layout(image.shape, use_grid=False)
    return draw_grid(canvas)


def draw_grid(image: np.ndarray, layout: GridLayout | None = None) -> tuple[np.ndarray, GridLayout]:
    """Put ``image`` (uint8 (H, W, 3)) on a white canvas with tick margins and draw the grid.

    ``layout`` (default :func:`grid_layout`, unscaled) says where the image goes and
    at what scale; ``image`` must already have the layout's ``image_height`` x
    ``image_width`` (see :func:`render_picture`). Returns ``(prompt, layout)``;
    ``prompt`` is uint8 (H', W', 3).
    """
    _check_image(image)
    if layout is None:
        layout = grid_layout(image.shape[:2])
    ih, iw = layout.image_height, layout.image_width
    if image.shape[:2] != (ih, iw):
        raise GeometryError(f"image {image.shape[:2]} does not fit layout's {(ih, iw)}")
    with _RENDER_LOCK:
        base, rows, cols, rgb, alpha = _grid_blend(layout)
    # the grid over white, the image pasted in, and only the grid's own pixels
    # inside the image blended again: the same pixels as blending the whole canvas
    out = base.copy()
    oy, ox = layout.offset_y, layout.offset_x
    out[oy : oy + ih, ox : ox + iw] = image
    under = image[rows, cols].astype(np.float32)
    blended = under * (1.0 - alpha[:, None]) + rgb * alpha[:, None]
    out[rows + oy, cols + ox] = np.clip(np.rint(blended), 0, 255).astype(np.uint8)
    return out, layout


@lru_cache(maxsize=1)
def _tint_table() -> np.ndarray:
    """uint8 (256, 1, 3): each channel value under the region's tint (an OpenCV LUT),
    ``rint(v * (1 - REGION_FILL_ALPHA) + REGION_RGB * REGION_FILL_ALPHA)`` in float32."""
    levels = np.arange(256, dtype=np.float32)[:, None]
    red = np.asarray(REGION_RGB, dtype=np.float32)
    tinted = levels * (1.0 - REGION_FILL_ALPHA) + red * REGION_FILL_ALPHA
    return np.clip(np.rint(tinted), 0, 255).astype(np.uint8).reshape(256, 1, 3)


def overlay_region(image: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``image`` (uint8 (H, W, 3)) with ``mask`` (bool (H, W)) tinted red and outlined."""
    import cv2

    _check_image(image)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != image.shape[:2]:
        raise GeometryError(f"region mask {mask.shape} differs from image {image.shape[:2]}")
    out = image.copy()
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size:
        # the tint on the mask's bounding box only: a region is a small part of the table
        box = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
        inside, window = mask[box], out[box]
        # the tint is per channel affine in the value: a lookup table, not float math
        np.copyto(window, cv2.LUT(window, _tint_table()), where=inside[..., None])
        contours, _ = cv2.findContours(
            mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE
        )
        out = np.ascontiguousarray(out)
        cv2.drawContours(out, contours, -1, REGION_RGB, REGION_CONTOUR_PX, lineType=cv2.LINE_8)
    return out


# Pictures fitted to a model's size limit (the VLM path): the image is resized
# before the grid is drawn, so the grid's text is rendered at its final size.
READABLE_FONT_PX = 20.0  # tick-label em height; digits are ~0.7 em = 14 px of ink
MIN_LINE_SPACING_PX = 40  # grid lines at least this far apart in the sent picture
_STEPS = (100, 200, 500, 1000, 2000, 5000, 10000)
_STRIDES = (1, 2, 5, 10, 20, 50)


@dataclass(frozen=True)
class PictureLimits:
    """The size a picture sent to a model may have, so the server does not shrink it
    (and with it the tick labels) further.

    Attributes:
        max_side: longest side, pixels.
        max_short_side: shortest side (OpenAI's 768 px for ``detail: high``), or None.
        max_pixels: width x height (Qwen's max_pixels), or None.
        multiple_of: both sides rounded up to a multiple (Qwen's 28-pixel patches) by
            widening the right and bottom margins, so the server's resize is the identity.
        font_px: tick-label font size in the sent picture, pixels.
    """

    max_side: int = 2048
    max_short_side: int | None = None
    max_pixels: int | None = None
    multiple_of: int = 1
    font_px: float = READABLE_FONT_PX

    def __post_init__(self) -> None:
        if self.max_side < 64 or (self.max_short_side is not None and self.max_short_side < 64):
            raise GeometryError(f"picture limits too small to draw a grid: {self}")
        if self.multiple_of < 1 or self.font_px <= 0:
            raise GeometryError(f"invalid picture limits: {self}")

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def fit_layout(
    shape: tuple[int, int] | Iterable[int], use_grid: bool, limits: PictureLimits
) -> GridLayout:
    """The layout of a picture for an image of ``shape`` (H, W) that fits ``limits``.

    The image is scaled down (never up) by the largest factor that fits; margins
    are sized for ``limits.font_px`` labels; the grid step is the paper's 100
    original pixels unless lines would come closer than MIN_LINE_SPACING_PX in the
    picture (then 200, 500, 1000, ...), and tick values are written on every
    ``label_stride``-th line so that they do not overlap.
    """
    h, w = (int(v) for v in tuple(shape)[:2])
    if h <= 0 or w <= 0:
        raise GeometryError(f"image size must be positive, got {h}x{w}")
    f = float(limits.font_px)
    if use_grid:
        digits = len(str(max(h, w)))
        left = math.ceil(f * (0.65 * digits + 1.7)) + 8
        bottom = math.ceil(f * 2.7) + 6
        top = math.ceil(f * 0.8)
        right = math.ceil(f * 0.4 * digits) + 4
    else:
        left = bottom = top = right = 0
    mw, mh = left + right, top + bottom
    s = 1.0
    s = min(s, (limits.max_side - mw) / w, (limits.max_side - mh) / h)
    if limits.max_short_side is not None:
        if w <= h:
            s = min(s, (limits.max_short_side - mw) / w)
        else:
            s = min(s, (limits.max_short_side - mh) / h)
    m = limits.multiple_of

    def padded(v: int) -> int:
        return -(-v // m) * m

    if limits.max_pixels is not None:
        # (w s + mw)(h s + mh) <= P, solved for s
        a, b, c = w * h, w * mh + h * mw, mw * mh - limits.max_pixels
        s = min(s, (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a))
    if s <= 0:
        raise GeometryError(f"picture limits {limits} leave no room for the image")
    while True:
        iw, ih = max(1, math.floor(w * s + 1e-9)), max(1, math.floor(h * s + 1e-9))
        pw, ph = padded(iw + mw), padded(ih + mh)
        if limits.max_pixels is None or pw * ph <= limits.max_pixels or s < 1e-3:
            break
        s *= 0.995
    sx, sy = iw / w, ih / h
    step = stride = 0
    if use_grid:
        smin = min(sx, sy)
        step = next((st for st in _STEPS if st * smin >= MIN_LINE_SPACING_PX), _STEPS[-1])
        label_w = f * 0.65 * len(str(max(h, w))) + 0.6 * f
        stride = next((k for k in _STRIDES if k * step * smin >= label_w), _STRIDES[-1])
    return GridLayout(
        h,
        w,
        offset_x=left,
        offset_y=top,
        prompt_height=ph,
        prompt_width=pw,
        step=step,
        scale_x=sx,
        scale_y=sy,
        label_stride=max(stride, 1),
        font_px=f,
    )


def render_picture(
    image: np.ndarray,
    region: np.ndarray | Iterable[Ellipse] | None,
    use_grid: bool,
    limits: PictureLimits,
) -> tuple[np.ndarray, GridLayout]:
    """The visual prompt as a model receives it: the region drawn at full size, the
    image resized (OpenCV INTER_AREA) to fit ``limits``, then the grid with readable
    labels drawn on the resized picture. Tick values stay original-image pixels.

    Returns ``(picture, layout)``: uint8 (H', W', 3) and the exact map back
    (:meth:`GridLayout.to_original`).
    """
    import cv2

    _check_image(image)
    canvas = image
    if region is not None:
        mask = region if isinstance(region, np.ndarray) else _ellipse_mask(region, image.shape)
        canvas = overlay_region(image, mask)
    layout = fit_layout(image.shape[:2], use_grid, limits)
    iw, ih = layout.image_width, layout.image_height
    if (ih, iw) != canvas.shape[:2]:
        canvas = cv2.resize(canvas, (iw, ih), interpolation=cv2.INTER_AREA)
    if use_grid:
        return draw_grid(np.ascontiguousarray(canvas), layout)
    out = np.full((layout.prompt_height, layout.prompt_width, 3), 255, dtype=np.uint8)
    out[:ih, :iw] = canvas
    return out, layout


def image_digest(image: np.ndarray) -> str:
    """A short content hash of an image array: the first 16 hex digits of the SHA-256
    of its shape, dtype and bytes (:func:`c2fspace.core.digest.array_digest`)."""
    return array_digest(image)[:16]


# ----------------------------------------------------------------------------- helpers


def _check_image(image: np.ndarray) -> None:
    if not isinstance(image, np.ndarray) or image.ndim != 3 or image.shape[2] != 3:
        raise GeometryError(
            f"a visual prompt needs an RGB image (H, W, 3), got {getattr(image, 'shape', image)}"
        )
    if image.dtype != np.uint8:
        raise GeometryError(f"a visual prompt needs a uint8 image, got {image.dtype}")


def _ellipse_mask(ellipses: Iterable[Ellipse], shape: tuple[int, ...]) -> np.ndarray:
    return rasterise_ellipses(list(ellipses), shape[:2])


@lru_cache(maxsize=16)
def _grid_blend(
    layout: GridLayout,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The grid layer of a layout prepared for blending, once per layout.

    Returns the grid over a white canvas, uint8 (H', W', 3), and the grid's
    pixels over the image itself: their rows and columns in the layout's image
    pixels (int64 (K,) each), colour float32 (K, 3) and alpha float32 (K,).
    """
    rgb, alpha = _grid_layer(layout)
    white = np.float32(255.0) * (1.0 - alpha[..., None]) + rgb * alpha[..., None]
    base = np.clip(np.rint(white), 0, 255).astype(np.uint8)
    oy, ox = layout.offset_y, layout.offset_x
    inner = alpha[oy : oy + layout.image_height, ox : ox + layout.image_width]
    rows, cols = np.nonzero(inner > 0)
    out = (base, rows, cols, rgb[rows + oy, cols + ox], inner[rows, cols])
    for arr in out:
        arr.setflags(write=False)
    return out


@lru_cache(maxsize=16)
def _grid_layer(layout: GridLayout) -> tuple[np.ndarray, np.ndarray]:
    """The grid, ticks and labels rendered once per layout.

    Returns float32 colour (H', W', 3) in [0, 255] and alpha (H', W') in [0, 1]. The
    axes span exactly the image's pixels of the prompt and the data limits are
    ``[-0.5, W - 0.5]`` x ``[H - 0.5, -0.5]`` (original pixels), so data coordinate
    ``k`` is the centre of original pixel ``k`` whatever the layout's scale.
    """
    # the Agg canvas directly: no pyplot state, no global backend switch
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    h, w = layout.height, layout.width
    ih, iw = layout.image_height, layout.image_width
    fw, fh = layout.prompt_width, layout.prompt_height
    fig = Figure(figsize=(fw / GRID_DPI, fh / GRID_DPI), dpi=GRID_DPI)
    fig.patch.set_alpha(0.0)
    canvas = FigureCanvasAgg(fig)
    # axes rectangle in figure fractions, from the bottom-left corner
    ax = fig.add_axes(
        (
            layout.offset_x / fw,
            (fh - layout.offset_y - ih) / fh,
            iw / fw,
            ih / fh,
        )
    )
    ax.patch.set_alpha(0.0)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    lw_pt = GRID_LINE_WIDTH_PX * 72.0 / GRID_DPI
    xs, ys = layout.ticks_x(), layout.ticks_y()
    for x in xs:
        ax.axvline(x, color="black", linewidth=lw_pt, solid_capstyle="butt", snap=False)
    for y in ys:
        ax.axhline(y, color="black", linewidth=lw_pt, solid_capstyle="butt", snap=False)
    k = max(1, layout.label_stride)
    font_pt = layout.font_px * 72.0 / GRID_DPI
    unscaled = layout.font_px == TICK_FONT_SIZE_PT * GRID_DPI / 72.0
    label_pt = LABEL_FONT_SIZE_PT if unscaled else font_pt
    ax.set_xticks(xs[::k])
    ax.set_yticks(ys[::k])
    ax.set_xticklabels([str(x) for x in xs[::k]], fontsize=font_pt)
    ax.set_yticklabels([str(y) for y in ys[::k]], fontsize=font_pt)
    ax.tick_params(length=3 if unscaled else font_pt / 3, width=lw_pt, pad=2)
    ax.set_xlabel("x axis", fontsize=label_pt, labelpad=2)
    ax.set_ylabel("y axis", fontsize=label_pt, labelpad=2)
    for spine in ax.spines.values():
        spine.set_visible(False)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba(), dtype=np.float32)
    if rgba.shape[:2] != (fh, fw):  # pragma: no cover - guards against DPI rounding
        raise GeometryError(f"grid rendered at {rgba.shape[:2]}, expected {(fh, fw)}")
    alpha = rgba[..., 3] / 255.0
    rgb = rgba[..., :3].copy()  # black ink: the same whether Agg premultiplies or not
    rgb.setflags(write=False)
    alpha.setflags(write=False)
    return rgb, alpha
