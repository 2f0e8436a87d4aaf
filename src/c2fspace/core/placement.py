"""Footprint-aware placement: where the moved object's footprint fits in a region.

:func:`placement_pose` is the pose search (the paper places the picked object where
its footprint overlaps the refined probability map most): for every candidate
in-plane rotation it correlates the rotated footprint with the probability map
(``cv2.filter2D``, DFT-based for large kernels; no Python loop over positions) and
penalises footprint pixels outside the region mask (or the image) and on obstacles,
so the chosen pose keeps the whole footprint inside and free when it can.
:func:`place_footprint` runs it for a :class:`~c2fspace.core.region.Region` inside a
workspace (where the region and a second reading of it, the coarse stage's support,
agree first) and returns the :class:`~c2fspace.core.region.Placement` with an honest
``fits`` / ``score`` measured on the rasterised footprint; :func:`footprint_fit`
is that measurement, shared by the Grounder and the benchmark's placement score.

Frames: image pixels ``(x, y)``, origin top-left, x right, y down; masks bool
(H, W) indexed ``[y, x]``; an integer pixel coordinate is the pixel's centre.
``PlacementPose.theta`` is the footprint's rotation in degrees from +x toward +y
(the :class:`~c2fspace.core.geometry.Ellipse` convention: clockwise on screen)
about the footprint's centroid, relative to the footprint as given;
``Placement.yaw`` is the same rotation in radians counter-clockwise on screen
(``yaw = -radians(theta)``). The world lifting lives in :mod:`c2fspace.sim.placement`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from c2fspace.core.errors import GeometryError
from c2fspace.core.masks import polygon_mask
from c2fspace.core.region import Placement, Region
from c2fspace.core.scene import SceneObject

__all__ = [
    "PlacementPose",
    "placement_pose",
    "rotated_footprint",
    "footprint_at",
    "place_footprint",
    "placed_footprint",
    "footprint_fit",
    "footprint_slack",
    "supporting_objects",
    "obstacle_mask",
    "object_footprint",
    "DEFAULT_ANGLES",
    "CLEARANCE",
    "SPREAD",
    "CORE_QUANTILES",
    "SUPPORT_SHARE",
]

#: Candidate rotations of the footprint, degrees (a half turn: most footprints are
#: near-symmetric under 180 degrees, and a region rarely prefers one end).
DEFAULT_ANGLES: tuple[float, ...] = tuple(float(a) for a in range(0, 180, 15))
#: The clearance (pixels at 480 px image height) :func:`place_footprint` seeks between
#: the footprint and the edge of the free region before it prefers probability: a
#: footprint that only just fits leaves the region where the region's edge is uncertain.
CLEARANCE = 5.0
#: How far around the footprint (pixels at 480 px image height) the probability is
#: averaged to rank the poses that keep that clearance.
SPREAD = 5.0
#: The region's confident core: its pixels at or above this quantile of the region's
#: probability. The footprint is fitted there first, then in the whole region.
CORE_QUANTILES: tuple[float, ...] = (0.8, 0.5)
#: An object covering at least this share of a region's pixels is what the region is
#: put on or in (the tray of "inside the tray"), not an obstacle for the footprint.
SUPPORT_SHARE = 0.3
#: Weight of the outside-the-region fraction against the mean probability under the
#: footprint. Above 1, any pose that is fully inside beats any pose that is not.
OUTSIDE_PENALTY = 2.0
#: Weight of the overlap with obstacles (other objects), same units.
OBSTACLE_PENALTY = 4.0


@dataclass(frozen=True)
class PlacementPose:
    """A placement in image pixels.

    Attributes:
        x, y: where the footprint's centroid goes, pixels (x right, y down).
        theta: footprint rotation, degrees from +x toward +y, about its centroid.
        score: mean probability under the footprint minus the penalties (higher is better).
        inside_fraction: fraction of the placed footprint inside the region mask.
    """

    x: float
    y: float
    theta: float
    score: float
    inside_fraction: float = float("nan")

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.x, self.y, self.theta, self.score)):
            raise GeometryError(f"placement pose values must be finite, got {self}")

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


# ----------------------------------------------------------------------------- search


def placement_pose(
    region: Region | np.ndarray,
    footprint_mask: np.ndarray,
    angles: Iterable[float] = DEFAULT_ANGLES,
    *,
    obstacle_mask: np.ndarray | None = None,
    outside_penalty: float = OUTSIDE_PENALTY,
    obstacle_penalty: float = OBSTACLE_PENALTY,
    centres: np.ndarray | None = None,
) -> PlacementPose:
    """Find the pose whose rotated footprint overlaps the region's probability most.

    For every angle the footprint is rotated about its centroid and correlated with
    the probability map; the score of a position is::

        mean(P under footprint) - outside_penalty * fraction outside the region
                                 - obstacle_penalty * fraction on obstacles

    where pixels beyond the image count as outside. Only positions inside
    ``centres`` (bool (H, W); default the region's mask) are candidates when it has
    any pixel: a footprint that fits nowhere is still put where the region is, not
    where it merely avoids penalties (a far corner, off every obstacle, would
    otherwise outscore a small region hemmed in by objects). The best (position,
    angle) wins; ties go to the first angle.

    Args:
        region: a :class:`Region` (its ``probability`` and ``mask`` are used), or a
            float (H, W) probability map in [0, 1] (mask: Otsu's threshold of it), or
            a bool (H, W) mask (probability 1 inside).
        footprint_mask: bool (h, w) mask of the object's footprint, at any position
            (for example the object's full-image mask); only its shape matters.
        angles: candidate rotations in degrees (from +x toward +y).
        obstacle_mask: optional bool (H, W) mask of pixels the footprint must avoid
            (other objects).
        outside_penalty, obstacle_penalty: penalty weights (see above).

    Returns:
        The best :class:`PlacementPose` (pixels); ``theta`` is relative to the
        footprint as given.
    """
    prob, mask = _probability_and_mask(region)
    fp = _check_footprint(footprint_mask)
    angles = [float(a) for a in angles]
    if not angles:
        raise GeometryError("placement_pose needs at least one candidate angle")
    if obstacle_mask is not None:
        obstacle_mask = np.asarray(obstacle_mask, dtype=bool)
        if obstacle_mask.shape != prob.shape:
            raise GeometryError(
                f"obstacle mask has shape {obstacle_mask.shape}, expected {prob.shape}"
            )
    import cv2

    def correlate(image: np.ndarray, kernel: np.ndarray) -> np.ndarray:
        # cv2.filter2D is a correlation (no flip) anchored at the kernel centre, with
        # a DFT for large kernels; zeros beyond the image.
        return cv2.filter2D(image, cv2.CV_32F, kernel, borderType=cv2.BORDER_CONSTANT)

    inside_map = mask.astype(np.float32)
    allowed = mask if centres is None else np.asarray(centres, dtype=bool)
    if allowed.shape != prob.shape:
        raise GeometryError(f"centres mask has shape {allowed.shape}, expected {prob.shape}")
    candidates = bool(allowed.any())
    obstacle_map = None if obstacle_mask is None else obstacle_mask.astype(np.float32)
    best: tuple[float, int, int, float, float] | None = None
    for theta in angles:
        # Odd-sized kernels centred on the footprint centroid: output[y, x] is the
        # footprint placed with its centroid at (x, y).
        kernel = rotated_footprint(fp, theta).astype(np.float32)
        area = float(kernel.sum())
        mean_p = correlate(prob, kernel) / area
        inside = correlate(inside_map, kernel) / area
        score = mean_p - outside_penalty * (1.0 - inside)
        if obstacle_map is not None:
            score = score - obstacle_penalty * correlate(obstacle_map, kernel) / area
        if candidates:
            score = np.where(allowed, score, -np.inf)
        idx = int(np.argmax(score))
        y, x = divmod(idx, score.shape[1])
        s = float(score[y, x])
        if best is None or s > best[0] + 1e-9:
            best = (s, x, y, theta, float(np.clip(inside[y, x], 0.0, 1.0)))
    assert best is not None  # angles is non-empty
    s, x, y, theta, inside_fraction = best
    return PlacementPose(float(x), float(y), theta, s, inside_fraction)


def rotated_footprint(footprint_mask: np.ndarray, theta: float) -> np.ndarray:
    """The footprint rotated by ``theta`` degrees about its centroid, as a kernel.

    Returns:
        bool (k, k) with odd ``k``; the footprint's centroid (rounded to its pixel)
        sits at the centre pixel ``(k // 2, k // 2)``.
    """
    import cv2

    fp = _check_footprint(footprint_mask)
    ys, xs = np.nonzero(fp)
    # Rotate about the centroid's pixel (not the sub-pixel centroid) so that 0 and 90
    # degrees map pixel centres onto pixel centres and keep the area exactly.
    cxf, cyf = float(round(xs.mean())), float(round(ys.mean()))
    reach = float(np.sqrt(((xs - cxf) ** 2 + (ys - cyf) ** 2).max())) + 2.0
    half = int(math.ceil(reach))
    k = 2 * half + 1
    # Rotation about the centroid by theta (x toward y), then a shift that puts the
    # centroid at the kernel centre. cv2's angle is counter-clockwise on screen,
    # which is -theta in our (y down) convention.
    m = cv2.getRotationMatrix2D((cxf, cyf), -theta, 1.0)
    m[0, 2] += half - cxf
    m[1, 2] += half - cyf
    out = cv2.warpAffine(
        fp.astype(np.uint8) * 255, m, (k, k), flags=cv2.INTER_LINEAR, borderValue=0
    )
    kernel = out >= 128
    if not kernel.any():  # a one-pixel footprint can vanish under interpolation
        kernel[half, half] = True
    return kernel


def footprint_at(
    footprint_mask: np.ndarray, pose: PlacementPose, shape: tuple[int, int]
) -> np.ndarray:
    """Rasterise the footprint placed at ``pose`` into a bool (H, W) mask of ``shape``."""
    kernel = rotated_footprint(footprint_mask, pose.theta)
    half = kernel.shape[0] // 2
    h, w = int(shape[0]), int(shape[1])
    out = np.zeros((h, w), dtype=bool)
    x0, y0 = round(pose.x) - half, round(pose.y) - half
    ky0, kx0 = max(0, -y0), max(0, -x0)
    ky1 = min(kernel.shape[0], h - y0)
    kx1 = min(kernel.shape[1], w - x0)
    if ky1 > ky0 and kx1 > kx0:
        out[y0 + ky0 : y0 + ky1, x0 + kx0 : x0 + kx1] = kernel[ky0:ky1, kx0:kx1]
    return out


# ----------------------------------------------------------------------------- helpers


def _probability_and_mask(region: Region | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(region, Region):
        return region.probability.astype(np.float32), region.mask
    arr = np.asarray(region)
    if arr.ndim != 2:
        raise GeometryError(f"region must be a Region or an (H, W) array, got shape {arr.shape}")
    if arr.dtype == bool:
        return arr.astype(np.float32), arr
    prob = arr.astype(np.float32)
    if not np.isfinite(prob).all() or prob.min() < 0 or prob.max() > 1:
        raise GeometryError("a probability map must be finite and lie in [0, 1]")
    if prob.max() - prob.min() < 1e-6:
        return prob, prob > 0
    from skimage.filters import threshold_otsu

    return prob, prob > threshold_otsu(prob)


def _check_footprint(footprint_mask: np.ndarray) -> np.ndarray:
    fp = np.asarray(footprint_mask)
    if fp.ndim != 2:
        raise GeometryError(f"footprint mask must be a 2-D (h, w) array, got shape {fp.shape}")
    fp = fp.astype(bool)
    if not fp.any():
        raise GeometryError("footprint mask is empty; pass the picked object's mask")
    return fp


# ----------------------------------------------------------------------------- placement


def supporting_objects(
    region_mask: np.ndarray, objects: Sequence[SceneObject], share: float = SUPPORT_SHARE
) -> list[SceneObject]:
    """The objects a region stands on or in: each covering at least ``share`` of the
    region's pixels (a tray for "inside the tray"; a region next to an object covers
    only its rim, if anything)."""
    region_mask = np.asarray(region_mask, dtype=bool)
    area = int(region_mask.sum())
    if area == 0:
        return []
    return [o for o in objects if int((o.mask & region_mask).sum()) >= share * area]


def obstacle_mask(
    region_mask: np.ndarray,
    objects: Sequence[SceneObject],
    moved: SceneObject | None = None,
) -> np.ndarray:
    """bool (H, W): the pixels the moved object's footprint must stay off: every
    object except ``moved`` itself and the objects the region stands on or in
    (:func:`supporting_objects`)."""
    region_mask = np.asarray(region_mask, dtype=bool)
    hosts = supporting_objects(region_mask, [o for o in objects if o is not moved])
    out = np.zeros(region_mask.shape, dtype=bool)
    for o in objects:
        if o is moved or any(o is h for h in hosts):
            continue
        out |= o.mask
    return out


def object_footprint(obj: SceneObject) -> np.ndarray:
    """bool (H, W): the object's footprint on the table: its ``footprint`` outline
    (``[[x, y], ...]`` pixels, as the benchmark's scene files give it, including what
    other objects hide) filled, else its visible mask."""
    filled = polygon_mask(obj.attributes.get("footprint"), obj.mask.shape)
    if filled is not None:
        return filled
    return obj.mask.copy()


def placed_footprint(
    footprint_mask: np.ndarray, placement: Placement, shape: tuple[int, int]
) -> np.ndarray:
    """The footprint placed at ``placement`` (point and yaw) as a bool (H, W) mask."""
    theta = -math.degrees(float(placement.yaw))
    pose = PlacementPose(placement.point[0], placement.point[1], theta, 0.0)
    return footprint_at(footprint_mask, pose, shape)


def footprint_fit(
    footprint_mask: np.ndarray,
    point: tuple[float, float],
    yaw: float,
    allowed: np.ndarray,
    obstacles: np.ndarray | None = None,
) -> tuple[float, bool]:
    """How well the footprint placed at ``point`` / ``yaw`` fits: ``(share, fits)``.

    ``share`` is the fraction of the rotated footprint's pixels that lie inside
    ``allowed`` (bool (H, W)) and off ``obstacles``; pixels beyond the image count
    as outside. ``fits`` is ``share == 1`` (every pixel inside and free).
    """
    allowed = np.asarray(allowed, dtype=bool)
    kernel = rotated_footprint(footprint_mask, -math.degrees(float(yaw)))
    total = int(kernel.sum())
    placed = placed_footprint(footprint_mask, Placement(point, yaw), allowed.shape)
    good = placed & allowed
    if obstacles is not None:
        good &= ~np.asarray(obstacles, dtype=bool)
    n_good = int(good.sum())
    return n_good / total, n_good == total


def place_footprint(
    region: Region,
    footprint_mask: np.ndarray,
    *,
    obstacles: np.ndarray | None = None,
    workspace: np.ndarray | None = None,
    angles: Iterable[float] = DEFAULT_ANGLES,
    object_id: int | None = None,
    clearance: float | None = None,
    spread: float | None = None,
    support: np.ndarray | None = None,
) -> Placement | None:
    """The point and yaw at which ``footprint_mask`` fits inside ``region``.

    The free region is the region's mask within ``workspace`` (bool (H, W);
    ``None``: the whole image) less ``obstacles`` (bool (H, W), e.g.
    :func:`obstacle_mask`). With a ``support`` (bool (H, W): a second, independent
    reading of where the region is, such as the coarse stage's pixel-exact
    :attr:`~c2fspace.core.region.CoarseRegion.support`), the footprint is fitted
    first where both agree (the free region within the support), then in the free
    region alone; the two disagree mostly along the edges, where a footprint that
    fits one of them only is most often outside the true region. In each, the
    footprint is fitted first in the confident core (its pixels at or above the
    :data:`CORE_QUANTILES` of the region's probability, the most confident first,
    and only in the connected part holding the most probable pixel), then, when it
    fits nowhere there, in all of it. Among the poses whose
    rotated footprint lies wholly in it, those keeping the largest clearance from its
    edge, up to ``clearance`` px (default :data:`CLEARANCE`), are kept, and the one
    with the highest mean probability over the footprint and ``spread`` px around it
    (default :data:`SPREAD`; both scaled to the image height) wins. When no pose fits
    wholly, :func:`placement_pose`'s penalised search gives the best partial one, centred
    in the first place it was sought (where the support and the free region agree).
    ``fits`` and ``score`` are then measured on the rasterised footprint in the whole
    free region (:func:`footprint_fit`).

    Returns:
        The :class:`Placement` (pixels; ``object_id`` as given), or ``None`` when
        the region (within the workspace) has no pixel.
    """
    mask = region.mask if workspace is None else region.mask & np.asarray(workspace, dtype=bool)
    if not mask.any():
        return None
    angles = [float(a) for a in angles]
    prob = np.where(mask, region.probability, 0.0).astype(np.float32)
    free = mask if obstacles is None else mask & ~np.asarray(obstacles, dtype=bool)
    cap = CLEARANCE * min(mask.shape) / 480.0 if clearance is None else float(clearance)
    spread = SPREAD * min(mask.shape) / 480.0 if spread is None else float(spread)
    fp = _check_footprint(footprint_mask)
    places = [free]
    if support is not None:
        agreed = free & np.asarray(support, dtype=bool)
        if agreed.any():
            places.insert(0, agreed)
    levels = [np.quantile(prob[mask], q) for q in CORE_QUANTILES]
    pose = None
    for place in places:
        for level in levels:  # the most confident core the footprint fits in
            core = _peak_component(place & (prob >= level), prob)
            pose = _deepest_pose(prob, core, fp, angles, cap, spread)
            if pose is not None:
                break
        if pose is None:
            pose = _deepest_pose(prob, place, fp, angles, cap, spread)
        if pose is not None:
            break
    if pose is None:  # it fits nowhere: the best partial pose, centred where it was sought
        pose = placement_pose(
            Region(probability=prob, mask=mask),
            footprint_mask,
            angles,
            obstacle_mask=obstacles,
            centres=places[0] if places[0].any() else mask,
        )
    # radians counter-clockwise on screen, in (-pi, pi]; + 0.0 turns -0.0 into 0.0
    yaw = math.atan2(math.sin(-math.radians(pose.theta)), math.cos(-math.radians(pose.theta))) + 0.0
    share, fits = footprint_fit(footprint_mask, (pose.x, pose.y), yaw, mask, obstacles)
    return Placement(
        point=(pose.x, pose.y), yaw=yaw, fits=fits, score=float(share), object_id=object_id
    )


def _peak_component(core: np.ndarray, prob: np.ndarray) -> np.ndarray:
    """The connected part of ``core`` (bool (H, W)) that holds its most probable pixel:
    a region made of several blobs is placed in the one the map trusts most."""
    import cv2

    if not core.any():
        return core
    n, labels = cv2.connectedComponents(core.astype(np.uint8), connectivity=8)
    if n <= 2:
        return core
    peak = np.unravel_index(int(np.argmax(np.where(core, prob, -1.0))), core.shape)
    return labels == labels[peak]


class _ClearanceSearch:
    """Where the rotated footprints fit in ``free`` (bool (H, W)) keeping a clearance.

    ``fits(i, d)`` is bool (H, W): the centres at which the footprint rotated by
    ``angles[i]`` has no pixel within ``d`` px of the edge of ``free`` (the image border
    is an edge; ``d = 0``: it lies wholly inside); ``deepest(cap)`` lists, per angle that
    fits at all, the largest whole clearance up to ``cap`` at which it still does.
    """

    def __init__(self, free: np.ndarray, fp: np.ndarray, angles: Sequence[float]) -> None:
        import cv2

        # distance of each free pixel to the nearest non-free pixel or the image border
        padded = np.pad(free.astype(np.uint8), 1)
        self.dist = cv2.distanceTransform(padded, cv2.DIST_L2, 5)[1:-1, 1:-1]
        self.kernels = [rotated_footprint(fp, theta).astype(np.float32) for theta in angles]
        self._cache: dict[tuple[int, float], np.ndarray] = {}

    @staticmethod
    def correlate(image: np.ndarray, kernel: np.ndarray) -> np.ndarray:
        import cv2

        return cv2.filter2D(image, cv2.CV_32F, kernel, borderType=cv2.BORDER_CONSTANT)

    def fits(self, i: int, d: float) -> np.ndarray:
        if (i, d) not in self._cache:
            # no footprint pixel at clearance <= d (counts are integers: < 0.5 is zero)
            near = (self.dist <= d).astype(np.float32)
            self._cache[(i, d)] = self.correlate(near, self.kernels[i]) < 0.5
        return self._cache[(i, d)]

    def deepest(self, cap: float) -> list[tuple[float, int]]:
        cap = float(np.floor(max(cap, 0.0)))
        n = len(self.kernels)
        # most regions leave the full clearance somewhere: try it first, one filter per angle
        found = [(cap, i) for i in range(n) if self.fits(i, cap).any()]
        if found:
            return found
        for i in range(n):
            if not self.fits(i, 0.0).any():
                continue
            lo, hi = 0, int(cap)  # clearance lo fits; find the largest that does
            while lo < hi:
                mid = (lo + hi + 1) // 2
                if self.fits(i, float(mid)).any():
                    lo = mid
                else:
                    hi = mid - 1
            found.append((float(lo), i))
        return found


def footprint_slack(
    footprint_mask: np.ndarray,
    allowed: np.ndarray,
    angles: Iterable[float] = DEFAULT_ANGLES,
    cap: float = 64.0,
) -> float | None:
    """How much room the best pose leaves: the largest whole clearance (px, at most
    ``cap``) between the footprint and the edge of ``allowed`` (bool (H, W); the image
    border is an edge) at which it still fits wholly at some position and rotation;
    0 when it fits only touching the edge, ``None`` when it fits nowhere.

    A ground truth whose slack is a pixel or two can be hit only by knowing its edges
    exactly; ``bench run --score placement`` reports success by slack."""
    allowed = np.asarray(allowed, dtype=bool)
    if not allowed.any():
        return None
    search = _ClearanceSearch(allowed, _check_footprint(footprint_mask), list(angles))
    found = search.deepest(cap)
    return max(d for d, _ in found) if found else None


def _deepest_pose(
    prob: np.ndarray,
    free: np.ndarray,
    fp: np.ndarray,
    angles: list[float],
    cap: float,
    spread: float = 0.0,
) -> PlacementPose | None:
    """The most probable pose among those whose footprint keeps the largest clearance
    (at most ``cap`` px) from the edge of ``free`` (bool (H, W); the image border is an
    edge); ``None`` when no pose fits wholly in ``free``."""
    import cv2

    if not free.any():
        return None
    search = _ClearanceSearch(free, fp, angles)
    kernels, fits, correlate = search.kernels, search.fits, search.correlate
    found = search.deepest(cap)
    if not found:
        return None
    depth = max(d for d, _ in found)
    best: tuple[float, int, int, float] | None = None
    for d, i in found:
        if d < depth:
            continue
        kernel = kernels[i]
        pk = kernel
        if spread > 0:  # the probability around the footprint too: away from doubtful edges
            r = int(round(spread))
            disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
            pk = cv2.dilate(np.pad(kernel, r), disc).astype(np.float32)
        mean_p = np.where(fits(i, depth), correlate(prob, pk) / float(pk.sum()), -1.0)
        idx = int(np.argmax(mean_p))
        y, x = divmod(idx, mean_p.shape[1])
        if best is None or float(mean_p[y, x]) > best[0] + 1e-9:
            best = (float(mean_p[y, x]), x, y, angles[i])
    assert best is not None  # found is non-empty and holds the deepest angle
    score, x, y, theta = best
    return PlacementPose(float(x), float(y), theta, score, 1.0)
