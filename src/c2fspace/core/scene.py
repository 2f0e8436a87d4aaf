"""The scene: a top-down RGB image of a table and the objects on it.

Image: ``np.ndarray`` uint8 (H, W, 3), RGB. Object masks: bool (H, W).
Frame: pixels, (x, y), origin top-left, x right, y down; arrays indexed ``[y, x]``.

On disk (the benchmark format, see docs/formats.md)::

    scenes/<id>.png           RGB image
    scenes/<id>.objects.png   uint16 label image, 0 = table, i = object i
    scenes/<id>.json          {"objects": [{"id": 1, "label": "mug", "color": "red",
                                            "container": false}, ...], ...}
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from c2fspace.core.errors import SceneError
from c2fspace.core.io import read_json_file, write_text_atomic

__all__ = [
    "SceneObject",
    "Scene",
    "load_image",
    "save_png",
    "load_mask",
    "read_mask_levels",
    "load_scene",
    "save_scene",
    "to_rgb8",
    "MAX_IMAGE_PIXELS",
]


@dataclass(frozen=True, eq=False)
class SceneObject:
    """One object on the table.

    Attributes:
        mask: bool (H, W), the object's visible pixels.
        label: category name such as ``"mug"``; optional (class-agnostic masks
            are enough for the physical validator).
        attributes: free-form facts such as ``{"color": "red", "container": True}``.
        id: the object's id in the scene's label image (1-based), when known.
    """

    mask: np.ndarray
    label: str | None = None
    attributes: dict[str, Any] = field(default_factory=dict)
    id: int | None = None

    def __post_init__(self) -> None:
        m = self.mask
        if not isinstance(m, np.ndarray) or m.ndim != 2:
            raise SceneError(
                f"object mask must be a 2-D (H, W) array, got {getattr(m, 'shape', type(m))}"
            )
        if m.dtype != bool:
            object.__setattr__(self, "mask", m.astype(bool))

    @property
    def area(self) -> int:
        """Number of mask pixels."""
        return int(self.mask.sum())

    @property
    def centroid(self) -> tuple[float, float]:
        """Centroid ``(x, y)`` in pixels; raises :class:`SceneError` for an empty mask."""
        ys, xs = np.nonzero(self.mask)
        if xs.size == 0:
            raise SceneError(f"object {self.id} ({self.label}) has an empty mask")
        return float(xs.mean()), float(ys.mean())

    @property
    def bbox(self) -> tuple[int, int, int, int]:
        """Bounding box ``(x0, y0, x1, y1)``, inclusive pixel indices."""
        ys, xs = np.nonzero(self.mask)
        if xs.size == 0:
            raise SceneError(f"object {self.id} ({self.label}) has an empty mask")
        return int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())

    @property
    def color(self) -> str | None:
        return self.attributes.get("color")

    @property
    def is_container(self) -> bool:
        return bool(self.attributes.get("container", False))

    def describe(self) -> str:
        """Short human-readable name, e.g. ``"red mug #3"``."""
        parts = [p for p in (self.color, self.label or "object") if p]
        return " ".join(parts) + (f" #{self.id}" if self.id is not None else "")


#: the shortest image side a scene may have (the refiner's superpixels need 2 px)
MIN_IMAGE_SIDE = 2


@dataclass(eq=False)
class Scene:
    """An RGB image and the objects in it.

    Attributes:
        image: uint8 (H, W, 3), RGB.
        objects: the objects; every mask is bool (H, W) of the image's size.
        id: scene id (the file stem in a benchmark), optional.
        meta: anything else the scene file carries (camera, generator facts).
        workspace: bool (H, W), the table or the robot's reachable area; regions and
            placement points never leave it. ``None``: the whole image.
        moved: the object the instruction moves, one of ``objects`` (by identity), when
            it is on the table: it is no obstacle for its own placement
            (:meth:`obstacle_mask`, :meth:`free_space_mask`). ``None``: none named.
    """

    image: np.ndarray
    objects: list[SceneObject] = field(default_factory=list)
    id: str | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    workspace: np.ndarray | None = None
    moved: SceneObject | None = None

    def __post_init__(self) -> None:
        img = self.image
        if not isinstance(img, np.ndarray) or img.ndim != 3 or img.shape[2] != 3:
            raise SceneError(
                f"image must be an RGB array of shape (H, W, 3), got "
                f"{getattr(img, 'shape', type(img))}"
            )
        if img.dtype != np.uint8:
            raise SceneError(f"image must be uint8, got {img.dtype}")
        if min(img.shape[:2]) < MIN_IMAGE_SIDE:
            raise SceneError(
                f"image is {img.shape[1]}x{img.shape[0]} pixels; a table picture needs at "
                f"least {MIN_IMAGE_SIDE} pixels on each side"
            )
        self.objects = list(self.objects)
        for i, obj in enumerate(self.objects):
            if not isinstance(obj, SceneObject):
                raise SceneError(f"objects[{i}] is a {type(obj).__name__}, not a SceneObject")
            if obj.mask.shape != img.shape[:2]:
                raise SceneError(
                    f"mask of object {obj.id if obj.id is not None else i} has shape "
                    f"{obj.mask.shape}, expected {img.shape[:2]} (the image's H, W)"
                )
        if self.workspace is not None:
            ws = np.asarray(self.workspace)
            if ws.shape != img.shape[:2]:
                raise SceneError(
                    f"workspace mask has shape {ws.shape}, expected {img.shape[:2]} (the image's H, W)"
                )
            if not ws.any():
                raise SceneError("workspace mask is empty: it must mark the table area")
            self.workspace = ws.astype(bool)
        if self.moved is not None and not any(self.moved is o for o in self.objects):
            raise SceneError(
                f"the moved object {self.moved.describe()} is not one of the scene's objects"
            )

    def workspace_mask(self, inset: int = 0) -> np.ndarray:
        """The workspace, bool (H, W): :attr:`workspace`, or the whole image when unset;
        with ``inset`` > 0, only its pixels at least ``inset`` px from its edge (the
        image border counts as an edge)."""
        ws = np.ones(self.shape, dtype=bool) if self.workspace is None else self.workspace
        if inset <= 0:
            return ws
        import cv2

        padded = np.pad(ws.astype(np.uint8), 1)
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * inset + 1, 2 * inset + 1))
        return cv2.erode(padded, k, borderType=cv2.BORDER_CONSTANT, borderValue=0)[
            1:-1, 1:-1
        ].astype(bool)

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` of the image."""
        return int(self.image.shape[0]), int(self.image.shape[1])

    @property
    def height(self) -> int:
        return self.shape[0]

    @property
    def width(self) -> int:
        return self.shape[1]

    def object_mask(self) -> np.ndarray:
        """Joint object mask, bool (H, W): the union of every object's mask."""
        out = np.zeros(self.shape, dtype=bool)
        for obj in self.objects:
            out |= obj.mask
        return out

    def obstacle_mask(self) -> np.ndarray:
        """bool (H, W): the union of every object's mask except the :attr:`moved` one."""
        out = np.zeros(self.shape, dtype=bool)
        for obj in self.objects:
            if obj is not self.moved:
                out |= obj.mask
        return out

    def free_space_mask(self, margin: int = 0) -> np.ndarray:
        """Free table space, bool (H, W): workspace pixels at least ``margin`` pixels from
        any obstacle (every object but the :attr:`moved` one)."""
        occupied = self.obstacle_mask()
        if margin > 0 and occupied.any():
            import cv2

            k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * margin + 1, 2 * margin + 1))
            occupied = cv2.dilate(occupied.astype(np.uint8), k).astype(bool)
        free = ~occupied
        if self.workspace is not None:
            free &= self.workspace
        return free

    def label_image(self) -> np.ndarray:
        """uint16 (H, W): 0 for the table, ``obj.id`` (or index + 1) for each object.

        Where masks overlap, the later object wins.
        """
        out = np.zeros(self.shape, dtype=np.uint16)
        for i, obj in enumerate(self.objects):
            out[obj.mask] = obj.id if obj.id is not None else i + 1
        return out

    def object_by_id(self, object_id: int) -> SceneObject:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise SceneError(f"scene {self.id} has no object with id {object_id}")

    def labels(self) -> list[str]:
        """The objects' descriptions, for error messages that say what is in the scene."""
        return [o.describe() for o in self.objects]


# ----------------------------------------------------------------------------- I/O


MAX_IMAGE_PIXELS = 100_000_000
"""The largest image :func:`load_image` reads (100 Mpx, e.g. 12000 x 8000); the
refiner works at a bounded working resolution, so larger photos only cost memory."""


def to_rgb8(im: Any) -> np.ndarray:
    """A PIL image as uint8 (H, W, 3) RGB, with high bit depths scaled, not clipped.

    16-bit grey (modes ``I;16*``, and ``I`` holding 16-bit values) maps 0..65535 to
    0..255; 32-bit integer greys are scaled by their own range; float images in
    [0, 1] are scaled by 255 (others are clipped). 16-bit RGB PNGs reach us as
    8-bit ``RGB`` from Pillow already (its high byte). Palette, grey-alpha and
    RGBA images are converted (alpha dropped).
    """
    mode = im.mode
    if mode.startswith("I;16") or mode in ("I", "F"):
        arr = np.asarray(im)
        if mode == "F":
            arr = arr.astype(np.float64)
            finite = np.isfinite(arr)
            arr = np.where(finite, arr, 0.0)
            scale = 255.0 if arr.max(initial=0.0) <= 1.0 else 1.0
            grey = np.clip(np.rint(arr * scale), 0, 255).astype(np.uint8)
        else:
            arr = arr.astype(np.int64)
            top = 65535 if (mode.startswith("I;16") or arr.max(initial=0) <= 65535) else arr.max()
            grey = np.clip((np.clip(arr, 0, None) * 255 + top // 2) // max(int(top), 1), 0, 255)
            grey = grey.astype(np.uint8)
        return np.repeat(grey[..., None], 3, axis=2)
    return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()


def load_image(path: str | os.PathLike) -> np.ndarray:
    """Read an image file as uint8 (H, W, 3) RGB.

    Grey, palette and RGBA images are converted; 16-bit and float images are
    scaled to 8 bits (:func:`to_rgb8`). Images over :data:`MAX_IMAGE_PIXELS`
    are refused with a :class:`SceneError`.
    """
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    if path.is_dir():
        raise SceneError(f"{path} is a folder, not an image: give the path of a PNG or JPEG file")
    if path.exists() and not path.is_file():
        raise SceneError(f"{path} is not a regular file (a device or a pipe): give a PNG or JPEG")
    if not path.is_file():
        raise SceneError(f"image not found: {path}")
    try:
        with Image.open(path) as im:
            w, h = im.size
            if w * h > MAX_IMAGE_PIXELS:
                raise SceneError(
                    f"image {path} is {w}x{h} ({w * h / 1e6:.0f} Mpx), over the "
                    f"{MAX_IMAGE_PIXELS / 1e6:.0f} Mpx limit; downscale it first"
                )
            return to_rgb8(im)
    except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError) as exc:
        raise SceneError(f"cannot read image {path}: {exc}") from exc


def read_mask_levels(path: str | os.PathLike) -> np.ndarray:
    """A mask file's values as decoded, (H, W) (the first channel of a colour mask);
    raise :class:`SceneError` when it is missing or unreadable."""
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    if not path.is_file():
        raise SceneError(f"mask not found: {path}")
    try:
        with Image.open(path) as im:
            arr = np.asarray(im)
    except (UnidentifiedImageError, OSError) as exc:
        raise SceneError(f"cannot read mask {path}: {exc}") from exc
    return arr[..., 0] if arr.ndim == 3 else arr


def load_mask(path: str | os.PathLike, shape: tuple[int, int] | None = None) -> np.ndarray:
    """Read a 0/255 (or 0/1) PNG mask as bool (H, W); check its size against ``shape``."""
    arr = read_mask_levels(path)
    if shape is not None and arr.shape != tuple(shape):
        raise SceneError(f"mask {path} has size {arr.shape}, expected {tuple(shape)} (H, W)")
    return arr > 0


def save_png(path: str | os.PathLike, array: np.ndarray) -> None:
    """Write an array as PNG atomically (temporary file, then rename).

    bool masks are written as 0 / 255 uint8; uint16 label images keep 16 bits.
    Deterministic bytes: no timestamps or other metadata.
    """
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arr = np.asarray(array)
    if arr.dtype == bool:
        arr = arr.astype(np.uint8) * 255
    if arr.dtype == np.uint16:
        im = Image.fromarray(arr.astype(np.uint16))  # mode I;16
    else:
        im = Image.fromarray(arr)
    tmp = path.with_name(path.name + ".tmp")
    im.save(tmp, format="PNG", optimize=False)
    os.replace(tmp, path)


def save_scene(scene: Scene, directory: str | os.PathLike, scene_id: str | None = None) -> Path:
    """Write a scene in the benchmark format under ``directory`` and return the JSON path.

    Writes ``<id>.png``, ``<id>.objects.png`` and ``<id>.json``. Object ids are
    kept when set, otherwise numbered from 1 in list order.
    """
    sid = scene_id or scene.id
    if not sid:
        raise SceneError("a scene needs an id to be saved (pass scene_id=...)")
    directory = Path(directory)
    ids = [o.id if o.id is not None else i + 1 for i, o in enumerate(scene.objects)]
    if len(set(ids)) != len(ids) or any(not 0 < i < 65536 for i in ids):
        raise SceneError(f"object ids must be unique and in 1..65535, got {ids}")
    labels = np.zeros(scene.shape, dtype=np.uint16)
    for oid, obj in zip(ids, scene.objects, strict=True):
        labels[obj.mask] = oid
    objects = []
    for oid, obj in zip(ids, scene.objects, strict=True):
        entry: dict[str, Any] = {"id": oid, "label": obj.label}
        entry.update({k: v for k, v in obj.attributes.items() if k not in ("id", "label")})
        objects.append(entry)
    save_png(directory / f"{sid}.png", scene.image)
    save_png(directory / f"{sid}.objects.png", labels)
    doc = {"id": sid, "width": scene.width, "height": scene.height, "objects": objects}
    if scene.workspace is not None:
        save_png(directory / f"{sid}.workspace.png", scene.workspace)
        doc["workspace"] = f"{sid}.workspace.png"
    doc.update({k: v for k, v in scene.meta.items() if k not in doc})
    json_path = directory / f"{sid}.json"
    write_text_atomic(json_path, json.dumps(doc, indent=1, sort_keys=True) + "\n")
    return json_path


def load_scene(path: str | os.PathLike, image: np.ndarray | None = None) -> Scene:
    """Read a scene written by :func:`save_scene` (or by hand in the same format).

    ``path`` is the scene JSON (``scenes/<id>.json``) or its stem; the label image
    (and the image, unless ``image`` is given) are found beside it. ``image``: the
    scene's RGB image (H, W, 3) uint8 when it was read from elsewhere (``ground
    IMAGE --objects SCENE.json``); the JSON and the label image must then be its
    size. Objects listed in the JSON but absent from the label image get an empty
    mask, which is an error.
    """
    path = Path(path)
    if path.suffix != ".json":
        path = path.with_name(path.name + ".json")
    if not path.is_file():
        raise SceneError(f"scene file not found: {path}")
    try:
        raw = read_json_file(path, SceneError)
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read scene file {path}: {exc}") from exc
    from c2fspace.core.scene_schema import parse_scene_document

    doc = parse_scene_document(raw, str(path))
    sid = path.name[: -len(".json")]
    if image is None:
        image = load_image(path.with_name(f"{sid}.png"))
    elif None not in (doc.height, doc.width) and (doc.height, doc.width) != image.shape[:2]:
        raise SceneError(
            f"{path} is {(doc.height, doc.width)} (H, W) but the image is {tuple(image.shape[:2])}"
        )
    objects: list[SceneObject] = []
    if doc.objects:
        labels = _load_label_image(path.with_name(f"{sid}.objects.png"), image.shape[:2])
        for entry in doc.objects:
            mask = labels == entry.id
            if not mask.any():
                raise SceneError(f"{path}: object id {entry.id} has no pixels in {sid}.objects.png")
            attrs = entry.model_dump(exclude={"id", "label"}, exclude_unset=True)
            objects.append(SceneObject(mask=mask, label=entry.label, attributes=attrs, id=entry.id))
    workspace = None
    if doc.workspace is not None:
        ws_path = (path.parent / doc.workspace).resolve()
        if path.parent.resolve() not in ws_path.parents:
            raise SceneError(
                f"{path}: workspace {doc.workspace!r} must be a file beside the scene file"
            )
        workspace = load_mask(ws_path, image.shape[:2])
    meta = {
        k: v for k, v in raw.items() if k not in ("objects", "id", "width", "height", "workspace")
    }
    return Scene(image=image, objects=objects, id=sid, meta=meta, workspace=workspace)


def _load_label_image(label_path: Path, shape: tuple[int, int]) -> np.ndarray:
    """The uint16 label image as int64 (H, W); errors name the file."""
    from PIL import Image, UnidentifiedImageError

    if not label_path.is_file():
        raise SceneError(f"label image not found: {label_path}")
    try:
        with Image.open(label_path) as im:
            if im.mode not in ("I;16", "I;16B", "I;16L", "I", "L", "P"):
                raise SceneError(
                    f"{label_path}: a label image is single-channel (8- or 16-bit ids), "
                    f"got mode {im.mode}"
                )
            labels = np.asarray(im).astype(np.int64)
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise SceneError(f"cannot read label image {label_path}: {exc}") from exc
    if labels.shape != tuple(shape):
        raise SceneError(
            f"{label_path} has size {labels.shape}, expected {tuple(shape)} (the image's)"
        )
    return labels
