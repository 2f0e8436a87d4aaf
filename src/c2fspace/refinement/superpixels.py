"""SLIC superpixels on the grayscale image, and the index that reduces pixels to them.

Two SLIC implementations are read (:attr:`SuperpixelConfig.method`):
scikit-image's SLIC (the default, 5 iterations: the shipped ``default``
weights; a weights file without a ``method`` is read as ``"skimage"``), run by
:mod:`.slic_bands` with scikit-image's kernel and a search window of
:attr:`SuperpixelConfig.window` grid steps, and
OpenCV's ``ximgproc`` SLIC (2 iterations: the shipped ``fast`` weights, a
labelling in a fraction of the time whose best fit of the ground truth is 0.03
IoU lower). The weights file records which one, and the refiner uses the one
its weights were trained on.

Frame: image pixels indexed ``[y, x]``; a label image is int32 (h, w) with the
superpixels numbered ``0 .. N-1`` without gaps. Superpixels are computed at the
*working resolution* (:meth:`SuperpixelConfig.working_shape`): the image itself
up to a long side of ``max_side`` pixels, a uniformly downscaled copy above it,
so that the graph stays near ``n_segments`` nodes however large the photo.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from c2fspace.core.errors import RefinementError

__all__ = [
    "SuperpixelConfig",
    "SuperpixelIndex",
    "grayscale",
    "slic_superpixels",
    "to_working",
    "REFERENCE_SHAPE",
    "REFERENCE_SEGMENTS",
    "SUPERPIXEL_METHODS",
]

REFERENCE_SHAPE = (480, 640)
REFERENCE_SEGMENTS = 500
#: SLIC has collapsed when it returns fewer than this share of the segments asked
#: (uniform noise gives one); it is then run again on the gray smoothed by these
#: sigmas (px), in turn, until it has not. Table images never come near it.
COLLAPSE_SHARE = 0.25
COLLAPSE_SIGMAS = (1.0, 2.0)
#: the SLIC implementations :func:`slic_superpixels` runs
SUPERPIXEL_METHODS = ("opencv", "skimage")


@dataclass(frozen=True)
class SuperpixelConfig:
    """How SLIC runs.

    Attributes:
        n_segments: requested superpixels for a 640x480 image; scaled with the
            image's pixel count for other sizes (SLIC returns roughly this many).
        compactness: scikit-image SLIC's compactness for a grayscale image in
            [0, 1] (``method="skimage"`` only).
        max_num_iter: SLIC iterations: scikit-image's 5 (close to converged on
            table images); OpenCV's 2 in :meth:`for_method` (the best superpixel
            labelling of the ground truth gains 0.01 IoU from 3 and costs 40 % more time).
        sigma: Gaussian pre-smoothing width, pixels of the working resolution.
        work_scale: SLIC runs on the image resized by this factor (area
            averaging) and the labels are scaled back by nearest neighbour. 0.5
            cuts SLIC's time about 4x, but on the generated benchmark the best
            superpixel labelling of the ground truth drops from IoU 0.85 to 0.72
            (the ground truth follows object outlines that a coarser SLIC
            misses), so the default is full resolution.
        max_side: the working resolution's long side: a larger image is
            downscaled (area averaging) to it before superpixels, features,
            graph and network, and the probability is projected back; 640
            keeps the 640x480 images the weights were trained on as they are.
        method: ``"skimage"`` or ``"opencv"`` (``cv2.ximgproc`` SLIC; needs the
            ``opencv-contrib-python-headless`` wheel).
        ruler: OpenCV SLIC's smoothness (spatial weight against the 0-255 gray
            difference; ``method="opencv"`` only). 20 adheres to object outlines
            on table images better than 10 (oracle IoU 0.836 against 0.788).
        window: scikit-image SLIC's search half-width in grid steps
            (``method="skimage"`` only; :mod:`.slic_bands`): 2.0 is
            scikit-image's own, and a weights file without the field was
            trained with it; 1.6 scans 0.64 of the pixels per centre, and the
            shipped ``default`` weights give the same benchmark IoU with it.
    """

    n_segments: int = REFERENCE_SEGMENTS
    compactness: float = 0.1
    max_num_iter: int = 5
    sigma: float = 0.0
    work_scale: float = 1.0
    max_side: int = max(REFERENCE_SHAPE)
    method: str = "skimage"
    ruler: float = 20.0
    window: float = 1.6

    def __post_init__(self) -> None:
        if self.n_segments < 2:
            raise RefinementError(f"n_segments must be at least 2, got {self.n_segments}")
        if self.compactness <= 0:
            raise RefinementError(f"compactness must be positive, got {self.compactness}")
        if self.max_num_iter < 1:
            raise RefinementError(f"max_num_iter must be at least 1, got {self.max_num_iter}")
        if not 0.0 < self.work_scale <= 1.0:
            raise RefinementError(f"work_scale must lie in (0, 1], got {self.work_scale}")
        if self.max_side < 16:
            raise RefinementError(f"max_side must be at least 16 pixels, got {self.max_side}")
        if self.method not in SUPERPIXEL_METHODS:
            raise RefinementError(
                f"superpixel method must be one of {', '.join(SUPERPIXEL_METHODS)}, "
                f"got {self.method!r}"
            )
        if self.ruler <= 0:
            raise RefinementError(f"ruler must be positive, got {self.ruler}")
        if not 0.0 < self.window <= 2.0:
            raise RefinementError(f"SLIC window must lie in (0, 2] grid steps, got {self.window}")

    @classmethod
    def for_method(
        cls,
        method: str,
        iterations: int | None = None,
        ruler: float | None = None,
        window: float | None = None,
    ) -> SuperpixelConfig:
        """The settings of ``method``'s shipped weights (scikit-image: 5 iterations,
        OpenCV: 2), with ``iterations`` (and OpenCV's ``ruler``, scikit-image's
        ``window``) instead when given."""
        preset = {"skimage": 5, "opencv": 2}
        if method not in preset:
            raise RefinementError(
                f"superpixel method must be one of {', '.join(SUPERPIXEL_METHODS)}, got {method!r}"
            )
        extra = {} if ruler is None else {"ruler": float(ruler)}
        if window is not None:
            extra["window"] = float(window)
        return cls(method=method, max_num_iter=iterations or preset[method], **extra)

    @classmethod
    def from_dict(cls, d: dict[str, float | str]) -> SuperpixelConfig:
        """The settings a weights file records. A file written before the ``method``
        field was trained on scikit-image's SLIC and reads as ``method="skimage"``;
        one written before the ``window`` field, with scikit-image's window (2.0)."""
        d = dict(d)
        d.setdefault("method", "skimage")
        d.setdefault("window", 2.0)
        return cls(**d)  # type: ignore[arg-type]

    def working_shape(self, shape: tuple[int, int]) -> tuple[int, int]:
        """The working resolution (h, w) of an (H, W) image: (H, W) itself when its
        long side is at most ``max_side``, else scaled so the long side is ``max_side``."""
        h, w = int(shape[0]), int(shape[1])
        long_side = max(h, w)
        if long_side <= self.max_side:
            return h, w
        scale = self.max_side / long_side
        return max(2, round(h * scale)), max(2, round(w * scale))

    def segments_for(self, shape: tuple[int, int]) -> int:
        """Requested superpixel count for an (H, W) image, scaled by pixel count."""
        scale = (shape[0] * shape[1]) / float(REFERENCE_SHAPE[0] * REFERENCE_SHAPE[1])
        return max(2, int(round(self.n_segments * scale)))

    def to_dict(self) -> dict[str, float | str]:
        return asdict(self)


def grayscale(image: np.ndarray) -> np.ndarray:
    """Grayscale of an RGB uint8 (H, W, 3) image (or an (H, W) image) as float32 in [0, 1]."""
    image = np.asarray(image)
    if image.ndim == 2:
        gray = image.astype(np.float32)
    elif image.ndim == 3 and image.shape[2] in (3, 4):
        rgb = image[..., :3].astype(np.float32)
        gray = rgb @ np.array([0.299, 0.587, 0.114], dtype=np.float32)  # ITU-R BT.601 luma
    else:
        raise RefinementError(f"image must be (H, W, 3) RGB or (H, W), got shape {image.shape}")
    if image.dtype == np.uint8:
        gray /= 255.0
    return np.clip(gray, 0.0, 1.0).astype(np.float32, copy=False)


def to_working(image: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """``image`` ((H, W) or (H, W, C)) resized to ``shape`` (h, w) by area averaging
    (the same array when it already has that size)."""
    import cv2

    if tuple(image.shape[:2]) == tuple(shape):
        return image
    return cv2.resize(image, (shape[1], shape[0]), interpolation=cv2.INTER_AREA)


def slic_superpixels(
    gray: np.ndarray, config: SuperpixelConfig | None = None, threads: int = 1
) -> np.ndarray:
    """SLIC superpixels of a grayscale float (H, W) image in [0, 1].

    Returns int32 (H, W) labels ``0 .. N-1``, every label used, each superpixel
    4-connected (SLIC's connectivity enforcement), by the implementation
    ``config.method`` names. When SLIC collapses on pixel noise (fewer than
    :data:`COLLAPSE_SHARE` of the segments asked), it runs again on the smoothed
    gray (:data:`COLLAPSE_SIGMAS`). ``threads``: scikit-image SLIC's row bands in
    parallel (:mod:`.slic_bands`; the labels do not depend on it).
    """
    import cv2

    config = config or SuperpixelConfig()
    gray = np.asarray(gray, dtype=np.float32)
    if gray.ndim != 2 or min(gray.shape) < 2:
        raise RefinementError(f"grayscale image must be (H, W) with H, W >= 2, got {gray.shape}")
    h, w = gray.shape
    work = gray
    if config.work_scale < 1.0:
        sh, sw = max(2, round(h * config.work_scale)), max(2, round(w * config.work_scale))
        work = cv2.resize(gray, (sw, sh), interpolation=cv2.INTER_AREA)
    want = config.segments_for(gray.shape)
    labels = _slic(work, want, config, threads)
    # pixel-level texture or noise ("a carpet", sensor noise) scatters SLIC's
    # assignment into specks that the connectivity step merges into a few huge
    # segments (uniform noise: one): smooth the gray first, as SLIC's sigma does
    for sigma in COLLAPSE_SIGMAS:
        if int(labels.max()) + 1 >= COLLAPSE_SHARE * want:
            break
        if sigma > config.sigma:  # no more smoothing than the config asks already
            labels = _slic(work, want, replace(config, sigma=sigma), threads)
    if labels.shape != (h, w):
        # nearest neighbour back to (H, W): each working pixel becomes a block,
        # which keeps every superpixel 4-connected
        rows = np.minimum((np.arange(h) * labels.shape[0]) // h, labels.shape[0] - 1)
        cols = np.minimum((np.arange(w) * labels.shape[1]) // w, labels.shape[1] - 1)
        labels = labels[rows[:, None], cols[None, :]]
    labels = labels.astype(np.int32, copy=False)
    # connectivity enforcement usually numbers them 0 .. N-1 already (the check
    # is a bincount, the relabelling a hash table over every pixel)
    if not np.bincount(labels.ravel()).all():
        from skimage.segmentation import relabel_sequential

        labels, _, _ = relabel_sequential(labels)
    return labels.astype(np.int32, copy=False)


def _slic(work: np.ndarray, n_segments: int, config: SuperpixelConfig, threads: int) -> np.ndarray:
    """Labels of ``work`` (float (h, w) in [0, 1]) by ``config.method``: int (h, w) from 0."""
    if config.method == "opencv":
        return _opencv_slic(work, n_segments, config)
    return _skimage_slic(work, n_segments, config, threads)


def _skimage_slic(
    work: np.ndarray, n_segments: int, config: SuperpixelConfig, threads: int = 1
) -> np.ndarray:
    """scikit-image's SLIC of a float (h, w) image in [0, 1] with ``config.window``,
    in ``threads`` row bands: int (h, w) labels from 0. The gray goes in as
    float64: SLIC runs faster on it than on float32 (69.9 against 79.0 ms at
    640x480, window 1.6; docs/model_card.md), and the benchmark IoU is the same."""
    from c2fspace.refinement.slic_bands import banded_slic

    return banded_slic(
        np.asarray(work, dtype=np.float64),
        n_segments,
        config.compactness,
        config.max_num_iter,
        window=config.window,
        threads=threads,
        sigma=config.sigma,
    )


def _opencv_slic(work: np.ndarray, n_segments: int, config: SuperpixelConfig) -> np.ndarray:
    """OpenCV's ``ximgproc`` SLIC of a float (h, w) image in [0, 1]: int32 (h, w) labels.

    The region size (the seeds' grid step, pixels) is ``sqrt(h w / n_segments)``
    with ``n_segments`` the count asked for the full image (the step scales with
    ``work_scale`` so the count stays); the gray levels go in as 0-255 uint8, the
    scale ``ruler`` is set against; segments under a quarter of the mean size are
    merged into a neighbour (OpenCV's connectivity enforcement, 4-neighbours).
    """
    import cv2

    ximgproc = getattr(cv2, "ximgproc", None)
    if ximgproc is None:
        raise RefinementError(
            "these refiner weights use OpenCV's SLIC superpixels (cv2.ximgproc), which this "
            "OpenCV lacks: pip install opencv-contrib-python-headless (it replaces "
            "opencv-python-headless)"
        )
    image = np.clip(np.rint(work * 255.0), 0, 255).astype(np.uint8)
    if config.sigma > 0:
        image = cv2.GaussianBlur(image, (0, 0), config.sigma)
    h, w = image.shape
    step = max(2, int(round(np.sqrt(h * w / max(1, n_segments)))))
    slic = ximgproc.createSuperpixelSLIC(
        image, algorithm=ximgproc.SLIC, region_size=step, ruler=float(config.ruler)
    )
    slic.iterate(config.max_num_iter)
    slic.enforceLabelConnectivity(25)
    return slic.getLabels()


@functools.lru_cache(maxsize=4)
def _pixel_coordinates(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat float64 x and y of every pixel of an (h, w) image, (h*w,) each, read-only
    (kept for the last few sizes: building them costs as much as using them)."""
    xs = np.tile(np.arange(w, dtype=np.float64), h)
    ys = np.repeat(np.arange(h, dtype=np.float64), w)
    xs.flags.writeable = False
    ys.flags.writeable = False
    return xs, ys


@dataclass(eq=False)
class SuperpixelIndex:
    """Pixels grouped by superpixel, for vectorised per-superpixel reductions.

    Attributes:
        labels: int32 (H, W) superpixel of each pixel, ``0 .. n-1``.
        n: number of superpixels.
        order: int64 (H*W,) flat pixel indices sorted by superpixel (stable).
        starts: int64 (n,) offset of each superpixel's first pixel in ``order``.
        counts: int64 (n,) pixels per superpixel (all positive).

    ``flat`` (property) is the labels as a flat native-integer (intp) array, made
    once: numpy's gathers and ``bincount`` cast int32 indices on every call, which
    costs more than the work itself (painting 480 values on 640x480 pixels: 0.8 ms
    with intp labels, 6 ms with int32 ones).
    """

    labels: np.ndarray
    n: int
    order: np.ndarray
    starts: np.ndarray
    counts: np.ndarray
    _centroids: np.ndarray | None = field(default=None, repr=False)
    _flat: np.ndarray | None = field(default=None, repr=False)

    @property
    def flat(self) -> np.ndarray:
        """intp (H*W,) superpixel of each pixel, row-major (read-only)."""
        if self._flat is None:
            flat = self.labels.ravel().astype(np.intp)
            flat.flags.writeable = False
            self._flat = flat
        return self._flat

    @classmethod
    def from_labels(cls, labels: np.ndarray) -> SuperpixelIndex:
        labels = np.asarray(labels)
        if labels.ndim != 2:
            raise RefinementError(f"labels must be (H, W), got shape {labels.shape}")
        flat = labels.ravel()
        if flat.size == 0 or flat.min() < 0:
            raise RefinementError("labels must be non-negative and non-empty")
        n = int(flat.max()) + 1
        counts = np.bincount(flat, minlength=n).astype(np.int64)
        if (counts == 0).any():
            raise RefinementError("labels must use every value 0 .. N-1 (relabel them first)")
        # a stable sort of 16-bit keys is a radix sort: the same order, 5x faster
        keys = flat.astype(np.uint16) if n <= 2**16 else flat
        order = np.argsort(keys, kind="stable")
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        return cls(labels.astype(np.int32, copy=False), n, order, starts, counts)

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.labels.shape[0]), int(self.labels.shape[1])

    def mean(self, values: np.ndarray) -> np.ndarray:
        """Per-superpixel mean of a float (H, W) map: float32 (n,)."""
        sums = np.bincount(self.flat, weights=np.ravel(values), minlength=self.n)
        return (sums / self.counts).astype(np.float32)

    def stats(self, values: np.ndarray) -> np.ndarray:
        """Per-superpixel mean, minimum and maximum of a float (H, W) map: float32 (n, 3)."""
        values = np.asarray(values, dtype=np.float32)
        if values.shape != self.labels.shape:
            raise RefinementError(
                f"map shape {values.shape} differs from labels {self.labels.shape}"
            )
        grouped = values.ravel()[self.order]
        mins = np.minimum.reduceat(grouped, self.starts)
        maxs = np.maximum.reduceat(grouped, self.starts)
        means = np.add.reduceat(grouped, self.starts, dtype=np.float64) / self.counts
        return np.stack([means, mins, maxs], axis=1).astype(np.float32)

    def fraction(self, mask: np.ndarray) -> np.ndarray:
        """Fraction of each superpixel's pixels inside a bool (H, W) mask: float32 (n,)."""
        inside = np.bincount(self.flat, weights=np.asarray(mask, bool).ravel(), minlength=self.n)
        return (inside / self.counts).astype(np.float32)

    def centroids(self) -> np.ndarray:
        """Centroid ``(x, y)`` of each superpixel in pixels: float32 (n, 2) (computed once)."""
        if self._centroids is None:
            h, w = self.shape
            # pixel x and y summed per superpixel by bincount (exact: integer sums far
            # below 2**53), ~3x faster than a divmod of the sorted flat indices
            flat = self.flat
            xs, ys = _pixel_coordinates(h, w)
            cx = np.bincount(flat, weights=xs, minlength=self.n) / self.counts
            cy = np.bincount(flat, weights=ys, minlength=self.n) / self.counts
            self._centroids = np.stack([cx, cy], axis=1).astype(np.float32)
        return self._centroids.copy()

    def project(self, node_values: np.ndarray) -> np.ndarray:
        """Paint per-superpixel values (n,) back to pixels: (H, W) of their dtype."""
        node_values = np.asarray(node_values)
        if node_values.shape != (self.n,):
            raise RefinementError(f"expected {self.n} node values, got shape {node_values.shape}")
        return node_values[self.flat].reshape(self.labels.shape)
