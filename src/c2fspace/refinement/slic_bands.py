"""SLIC on row bands in threads, with scikit-image's kernel and a chosen search window.

scikit-image's SLIC (``skimage.segmentation.slic``) is k-means over (gray, y, x):
each iteration gives every pixel to the nearest centre among those whose search
window covers it, then moves every centre to the mean of its pixels. Its
window is +-2 grid steps (a 4S x 4S square for a grid step S), and that scan is
most of the fine stage's cold time (about 100 of 150 ms at 640x480).

This module runs scikit-image's own compiled kernel: on one thread all
iterations in one call, on bands (or when a pixel would be left without a
centre) one iteration at a time with the centre update in numpy. That gives two things:

* **Bands.** The assignment of a row band of the image depends only on the
  centres whose windows reach it, so the bands are assigned in threads (the
  kernel releases the GIL) and put back together. The labels are the same
  bits as scikit-image's for any number of bands (tested), because a band is
  the kernel's own computation on fewer rows. The kernel takes its window from
  the number of centres it is given, so a band gets a few idle centres (or
  padding rows with idle centres in them) that set its window to the same
  size.
* **A window.** ``window`` is the search half-width in grid steps: 2.0 is
  scikit-image's, smaller ones scan fewer pixels per centre. 1.6 (a +-40 px
  window at the 25 px step of 500 superpixels on 640x480) costs 0.64 of the
  scan. On the generated benchmark the shipped weights give the same IoU with
  it (measurements in docs/model_card.md).

Frame: a grayscale float image (h, w) in [0, 1], pixels indexed ``[y, x]``;
labels are int (h, w), numbered from 0 in raster order of first appearance
(scikit-image's connectivity enforcement).

The kernel is scikit-image's private ``_slic_cython``; when the installed
version lacks it, :func:`banded_slic` warns once and runs the public ``slic``
(window 2.0, one thread) instead. A kernel whose arguments changed fails
``tests/refinement/test_slic_bands.py``, which compares against the public
``slic`` bit for bit.
"""

from __future__ import annotations

import functools
import os
import threading
import warnings
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from c2fspace.core.errors import RefinementError

__all__ = ["banded_slic", "kernel_available", "SKIMAGE_WINDOW"]

#: scikit-image's search half-width, in grid steps
SKIMAGE_WINDOW = 2.0
#: scikit-image's connectivity limits, in mean superpixel sizes
_MIN_SIZE_FACTOR, _MAX_SIZE_FACTOR = 0.5, 3.0
#: coverage is first checked on blocks of this many pixels a side
_BLOCK = 8

_POOL: ThreadPoolExecutor | None = None
_POOL_LOCK = threading.Lock()
_WARNED = False


def _kernel() -> tuple[Callable[..., Any], Callable[..., Any]] | None:
    """scikit-image's SLIC kernel and connectivity pass (None if absent)."""
    try:
        from skimage.segmentation._slic import (
            _enforce_label_connectivity_cython,
            _slic_cython,
        )
    except ImportError:
        return None
    return _slic_cython, _enforce_label_connectivity_cython


def kernel_available() -> bool:
    """Whether this scikit-image has the kernel the banded SLIC runs."""
    return _kernel() is not None


def _pool() -> ThreadPoolExecutor:
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = ThreadPoolExecutor(
                max_workers=max(1, os.cpu_count() or 1), thread_name_prefix="c2fspace-slic"
            )
        return _POOL


def _grid_step(rows: int, cols: int, n: int) -> tuple[int, int]:
    """The (y, x) step of scikit-image's ``regular_grid`` for n points on (1, rows, cols):
    the kernel's window is twice it."""
    from skimage.util import regular_grid

    grid = regular_grid((1, rows, cols), n)
    return int(grid[1].step or 1), int(grid[2].step or 1)


def _band_plan(rows: int, cols: int, half: int, n_real: int) -> tuple[int, int]:
    """(padding rows, centres to pass) so that the kernel's window on a band of
    ``rows`` x ``cols`` holding ``n_real`` centres is +-2*half: the fewest padding
    rows for which a centre count >= n_real (plus the padding's idle centres) has
    grid step ``half``."""
    win = 2 * half
    for pad in range(0, 4 * rows + 4 * win + 4):
        idle = _idle_centres(rows, pad, cols, win).shape[0]
        area = (rows + pad) * cols
        need = n_real + idle
        # the counts with step ``half``: area / (half + 0.5)**2 < n <= area / (half - 0.5)**2
        if need > area / (half - 0.5) ** 2:
            continue
        start = max(need, int(area / (half + 0.5) ** 2) + 1)
        for n_pass in (start, start + 1, start - 1):
            if n_pass >= need and _grid_step(rows + pad, cols, n_pass) == (half, half):
                return pad, n_pass
    raise RefinementError(f"no SLIC band plan for {rows}x{cols} with a +-{win} px window")


def _idle_centres(rows: int, pad: int, cols: int, win: int) -> np.ndarray:
    """(y, x) of idle centres whose windows cover the ``pad`` padding rows below a
    band of ``rows`` rows and reach none of the band's rows: (k, 2) float64."""
    if pad == 0:
        return np.zeros((0, 2))
    span = 2 * win + 1
    ys = np.arange(rows + win, rows + pad + win, span, dtype=np.float64)
    xs = np.arange(win, cols + win, span, dtype=np.float64)
    yy, xx = np.meshgrid(ys, xs, indexing="ij")
    return np.stack([yy.ravel(), xx.ravel()], axis=1)


def _covered(seg: np.ndarray, rows: int, cols: int, win: int) -> bool:
    """Whether every pixel of the (rows, cols) image lies in some centre's window
    ``[trunc(c - win), trunc(c + win + 1))`` (the kernel counts a pixel without
    a centre as centre -1 and writes out of bounds, so this is checked first)."""
    ok = np.isfinite(seg[:, 1]) & np.isfinite(seg[:, 2])
    cy, cx = seg[ok, 1], seg[ok, 2]  # in the kernel's float type, as it computes the bounds
    y0 = np.maximum(cy - win, 0).astype(np.int64)
    y1 = np.minimum((cy + win) + 1, rows).astype(np.int64)
    x0 = np.maximum(cx - win, 0).astype(np.int64)
    x1 = np.minimum((cx + win) + 1, cols).astype(np.int64)
    # blocks that a window holds whole (the last block may be short)
    nby, nbx = -(-rows // _BLOCK), -(-cols // _BLOCK)
    by0, bx0 = -(-y0 // _BLOCK), -(-x0 // _BLOCK)
    by1 = np.where(y1 >= rows, nby, y1 // _BLOCK)
    bx1 = np.where(x1 >= cols, nbx, x1 // _BLOCK)
    if _union_covers(by0, by1, bx0, bx1, nby, nbx):
        return True
    return _union_covers(y0, y1, x0, x1, rows, cols)


def _union_covers(
    y0: np.ndarray, y1: np.ndarray, x0: np.ndarray, x1: np.ndarray, rows: int, cols: int
) -> bool:
    """Whether the rectangles [y0, y1) x [x0, x1) cover the (rows, cols) grid."""
    keep = (y1 > y0) & (x1 > x0)
    y0, y1, x0, x1 = y0[keep], y1[keep], x0[keep], x1[keep]
    diff = np.zeros((rows + 1, cols + 1), np.int32)
    np.add.at(diff, (y0, x0), 1)
    np.add.at(diff, (y0, x1), -1)
    np.add.at(diff, (y1, x0), -1)
    np.add.at(diff, (y1, x1), 1)
    count = diff.cumsum(axis=0).cumsum(axis=1)[:rows, :cols]
    return bool((count > 0).all())


def _assign_band(
    kernel: Callable[..., Any],
    image: np.ndarray,
    seg: np.ndarray,
    r0: int,
    r1: int,
    half: int,
    step: float,
    out: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Write into ``out[r0:r1]`` the centre (index into ``seg``) of each pixel of rows
    [r0, r1) of ``image`` (1, H, W, 1): one assignment step of the kernel with a
    +-2*half window, run on those rows only.

    Returns the band's pixel count and y and x sums per centre, float64 (n,) each
    (whole numbers: adding the bands' is exact)."""
    win = 2 * half
    n = seg.shape[0]
    cy = seg[:, 1]
    # centres whose window can reach the band, in their order (ties go to the
    # lowest index, as in one pass over all of them); NaN (empty) centres never win
    sel = np.flatnonzero((cy + win + 1 > r0) & (cy - win < r1))
    rows, cols = r1 - r0, image.shape[2]
    pad, n_pass = _band_plan(rows, cols, half, sel.size)
    band = image[:, r0:r1]
    if pad:
        band = np.concatenate([band, np.zeros((1, pad) + band.shape[2:], band.dtype)], axis=1)
    band = np.ascontiguousarray(band)
    centres = np.zeros((n_pass, seg.shape[1]), seg.dtype)
    centres[: sel.size] = seg[sel]
    centres[: sel.size, 1] -= r0  # exact: |cy - r0| < cy for every centre that reaches
    centres[sel.size :, 1] = -1e9  # idle: an empty window
    idle = _idle_centres(rows, pad, cols, win)  # they cover the padding only
    centres[sel.size : sel.size + idle.shape[0], 1:3] = idle
    labels = _run_kernel(kernel, band, None, centres, step, 1)
    table = np.full(n_pass, -1, np.intp)
    table[: sel.size] = sel
    mine = out[r0:r1]
    np.take(table, labels[0, :rows], out=mine)
    flat = mine.ravel()
    ys, xs = _coordinates(rows, cols)
    return (
        np.bincount(flat, minlength=n).astype(np.float64),
        np.bincount(flat, ys, minlength=n) + r0 * np.bincount(flat, minlength=n),
        np.bincount(flat, xs, minlength=n),
    )


def _run_kernel(
    kernel: Callable[..., Any],
    image: np.ndarray,
    mask: np.ndarray | None,
    centres: np.ndarray,
    step: float,
    iterations: int,
) -> np.ndarray:
    """scikit-image's kernel on ``image`` (1, h, w, 1) with ``centres`` (k, 4), moved in
    place: intp (1, h, w) labels (plain SLIC: unit spacing, no SLIC-zero)."""
    spacing = np.ones(3, centres.dtype)
    return np.asarray(
        kernel(
            image,
            mask,
            centres,
            step,
            iterations,
            spacing,
            False,
            ignore_color=False,
            start_label=0,
        )
    )


@functools.lru_cache(maxsize=8)
def _coordinates(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat float64 y and x of a (rows, cols) grid, read-only."""
    ys = np.repeat(np.arange(rows, dtype=np.float64), cols)
    xs = np.tile(np.arange(cols, dtype=np.float64), rows)
    ys.flags.writeable = xs.flags.writeable = False
    return ys, xs


def _seeds(rows: int, cols: int, n_segments: int) -> tuple[np.ndarray, float]:
    """scikit-image's grid seeding of a (1, rows, cols) volume: (k, 3) float64 (z, y, x)
    centres and the step, the same as its ``_get_grid_centroids`` without the
    whole-image index grids."""
    from skimage.util import regular_grid

    grid = regular_grid((1, rows, cols), n_segments)
    zs, ys, xs = (np.arange(size)[g] for size, g in zip((1, rows, cols), grid, strict=True))
    z, y, x = np.meshgrid(zs, ys, xs, indexing="ij")
    centres = np.stack([z.ravel(), y.ravel(), x.ravel()], axis=1).astype(np.float64)
    return centres, max(float(g.step) if g.step is not None else 1.0 for g in grid)


def banded_slic(
    gray: np.ndarray,
    n_segments: int,
    compactness: float,
    max_num_iter: int,
    window: float = SKIMAGE_WINDOW,
    threads: int = 1,
    sigma: float = 0.0,
) -> np.ndarray:
    """SLIC superpixels of a grayscale float (h, w) image in [0, 1]: int (h, w) labels.

    With ``window=2.0`` the labels equal ``skimage.segmentation.slic(gray,
    n_segments, compactness, max_num_iter=..., sigma=..., channel_axis=None,
    start_label=0)`` for any ``threads``; a smaller ``window`` (grid steps,
    in (0, 2]) scans less. ``threads`` bands are assigned at once (fewer when
    the image is too short for them).
    """
    global _WARNED
    if not 0.0 < window <= SKIMAGE_WINDOW:
        raise RefinementError(f"SLIC window must lie in (0, 2] grid steps, got {window}")
    if threads < 1:
        raise RefinementError(f"SLIC threads must be at least 1, got {threads}")
    parts = _kernel()
    if parts is None:
        if not _WARNED:
            _WARNED = True
            warnings.warn(
                "this scikit-image lacks the SLIC kernel c2fspace runs in bands; using "
                "skimage.segmentation.slic (window 2.0, one thread), which is slower",
                stacklevel=2,
            )
        from skimage.segmentation import slic

        return np.asarray(
            slic(
                gray,
                n_segments=n_segments,
                compactness=compactness,
                max_num_iter=max_num_iter,
                sigma=sigma,
                channel_axis=None,
                start_label=0,
            )
        )
    kernel, connect = parts
    # scikit-image's preparation: float32 stays float32, gray scaled to [0, 1],
    # the (1, h, w, 1) volume, optional smoothing, colour divided by compactness
    image = np.array(gray, dtype=np.float32 if gray.dtype == np.float32 else np.float64)
    lo, hi = image.min(), image.max()
    image -= lo
    if hi != lo:
        image /= hi - lo
    image = image[np.newaxis, ..., np.newaxis]
    if sigma > 0:
        from skimage.filters import gaussian

        image = gaussian(image, sigma=[sigma, sigma, sigma, 0], mode="reflect").astype(
            image.dtype, copy=False
        )
    dtype = image.dtype
    h, w = image.shape[1], image.shape[2]
    centroids, grid_step = _seeds(h, w, n_segments)
    n = centroids.shape[0]
    seg = np.zeros((n, 4), dtype)
    seg[:, :3] = centroids
    step = dtype.type(grid_step)
    image = np.ascontiguousarray(image * (1.0 / compactness), dtype=dtype)
    grid = _grid_step(h, w, n)[0]
    half = max(1, int(round(window * grid / 2)))
    bands = _bands(h, w, half, threads)
    labels = _whole_image(kernel, image, seg, half, step, max_num_iter) if len(bands) == 1 else None
    if labels is None:
        labels = _iterate(kernel, image, seg, bands, half, step, max_num_iter)
    size = h * w / n
    out = connect(
        labels[np.newaxis],
        int(_MIN_SIZE_FACTOR * size),
        int(_MAX_SIZE_FACTOR * size),
        start_label=0,
    )
    return np.asarray(out)[0]


def _iterate(
    kernel: Callable[..., Any],
    image: np.ndarray,
    seg: np.ndarray,
    bands: list[tuple[int, int]],
    half: int,
    step: float,
    iterations: int,
) -> np.ndarray:
    """The iterations one at a time: each band's assignment (the first band in this
    thread, the others in the pool), then the centre update in numpy. Returns intp
    (H, W) labels of the last assignment."""
    h, w = image.shape[1], image.shape[2]
    flat = image.ravel()
    labels = np.empty((h, w), np.intp)
    for _ in range(iterations):
        use = half
        while not _covered(seg, h, w, 2 * use):  # never give the kernel a pixel without a centre
            use *= 2
        jobs: list[Future[Any]] = [
            _pool().submit(_assign_band, kernel, image, seg, r0, r1, use, step, labels)
            for r0, r1 in bands[1:]
        ]
        first = _assign_band(kernel, image, seg, bands[0][0], bands[0][1], use, step, labels)
        sums = [first] + [job.result() for job in jobs]
        seg = _update(seg, sums, labels.ravel(), flat)
    return labels


def _whole_image(
    kernel: Callable[..., Any],
    image: np.ndarray,
    seg: np.ndarray,
    half: int,
    step: float,
    iterations: int,
) -> np.ndarray | None:
    """All iterations in one kernel call on the whole image (1, H, W, 1): intp (H, W)
    labels, or None when a pixel was left without a centre (the caller then runs
    the iterations one by one, widening the window where it must).

    The window is set by idle centres that never get a pixel (they turn NaN after
    the first update and keep an empty window). The kernel runs with a mask of
    ones: the same labels as without one, but a pixel no window reaches is left
    out of the centre update (label -1) instead of being counted as centre -1.
    """
    h, w = image.shape[1], image.shape[2]
    n = seg.shape[0]
    pad, n_pass = _band_plan(h, w, half, n)
    if pad:
        return None
    centres = np.zeros((n_pass, seg.shape[1]), seg.dtype)
    centres[:n] = seg
    centres[n:, 1] = -1e9  # idle: an empty window
    everywhere = np.ones((1, h, w), np.uint8)
    labels = _run_kernel(kernel, image, everywhere, centres, step, iterations)
    if labels.min() < 0:
        return None
    return np.ascontiguousarray(labels[0], dtype=np.intp)


def _bands(h: int, w: int, half: int, threads: int) -> list[tuple[int, int]]:
    """Row bands [r0, r1) for ``threads`` threads: at least two windows tall each."""
    count = max(1, min(threads, h // (4 * half)))
    edges = [round(i * h / count) for i in range(count + 1)]
    return [(edges[i], edges[i + 1]) for i in range(count)]


def _update(
    seg: np.ndarray,
    sums: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
    labels: np.ndarray,
    flat: np.ndarray,
) -> np.ndarray:
    """The kernel's centre update from the bands' sums: each centre the mean
    (z, y, x, gray) of its pixels in the image's float type, the gray summed in
    raster order as the kernel adds (an empty centre becomes NaN)."""
    dtype = seg.dtype
    counts, ysum, xsum = (np.sum([band[i] for band in sums], axis=0) for i in range(3))
    new = np.zeros_like(seg)
    # y and x sums are whole numbers below 2**24: the same in float32 as in float64
    new[:, 1] = ysum
    new[:, 2] = xsum
    colour = np.zeros(seg.shape[0], dtype)
    np.add.at(colour, labels, flat)  # one pixel after another, as the kernel adds
    new[:, 3] = colour
    with np.errstate(invalid="ignore", divide="ignore"):
        new /= counts.astype(dtype)[:, None]
    return new
