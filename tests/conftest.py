"""Fixtures shared across the test tree: a tiny refiner, small synthetic tabletop
images and a tiny benchmark directory (for refinement, training and bench tests)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from c2fspace.core.scene import Scene, SceneObject, save_png, save_scene


@pytest.fixture(autouse=True)
def _no_model_hub(monkeypatch):
    """No test reaches the Hugging Face hub: model loads read the local cache only (a
    test of the probe of an unreachable hub unsets this itself)."""
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")


@pytest.fixture(scope="session")
def weights(tmp_path_factory):
    """A tiny randomly initialised refiner weights file (seeded), for pipeline-level tests
    that need a Refiner but not the shipped weights."""
    import torch

    from c2fspace.refinement.model import GPSConfig, GPSRefiner
    from c2fspace.refinement.refiner import RefinerSpec, save_weights

    torch.manual_seed(0)
    spec = RefinerSpec(model=GPSConfig(hidden=16, layers=2, heads=2))
    path = tmp_path_factory.mktemp("weights") / "tiny.pt"
    save_weights(path, GPSRefiner(spec.model), spec)
    return path


def synthetic_scene(seed: int, shape: tuple[int, int] = (120, 160)) -> Scene:
    """A table (textured gray) with two or three coloured boxes and discs."""
    rng = np.random.default_rng(seed)
    h, w = shape
    image = np.full((h, w, 3), 150, dtype=np.uint8)
    image = np.clip(image + rng.normal(0, 4, size=image.shape), 0, 255).astype(np.uint8)
    objects = []
    yy, xx = np.mgrid[0:h, 0:w]
    for i in range(int(rng.integers(2, 4))):
        cx, cy = rng.uniform(0.25 * w, 0.75 * w), rng.uniform(0.25 * h, 0.75 * h)
        r = rng.uniform(0.06, 0.1) * w
        if i % 2:
            mask = (np.abs(xx - cx) < r) & (np.abs(yy - cy) < 0.7 * r)
        else:
            mask = (xx - cx) ** 2 + (yy - cy) ** 2 < r**2
        for o in objects:
            mask &= ~o.mask
        if mask.sum() < 10:
            continue
        image[mask] = rng.integers(20, 240, size=3)
        objects.append(SceneObject(mask=mask, label=f"thing{i}", id=len(objects) + 1))
    return Scene(image=image, objects=objects, id=f"scene-{seed:04d}")


def right_of(obj: SceneObject, shape: tuple[int, int]) -> np.ndarray:
    """Ground truth 'to the right of obj': a box beside its bounding box."""
    x0, y0, x1, y1 = obj.bbox
    h, w = shape
    mask = np.zeros(shape, dtype=bool)
    width = max(8, (x1 - x0))
    mask[max(0, y0 - 4) : min(h, y1 + 4), min(w - 1, x1 + 4) : min(w, x1 + 4 + width)] = True
    return mask


def write_benchmark(root: Path, n_scenes: int = 6) -> Path:
    """A benchmark directory with train/val/test samples on synthetic scenes."""
    (root / "scenes").mkdir(parents=True)
    (root / "masks").mkdir()
    lines = []
    splits = ["train"] * (n_scenes - 2) + ["val", "test"]
    cats = ["single_unique", "single_nonunique", "multi_hop"]
    for i in range(n_scenes):
        scene = synthetic_scene(i)
        save_scene(scene, root / "scenes")
        for j, obj in enumerate(scene.objects[:2]):
            sid = f"{splits[i]}-{i:02d}{j}"
            gt = right_of(obj, scene.shape)
            save_png(root / "masks" / f"{sid}.png", gt.astype(np.uint8) * 255)
            lines.append(
                {
                    "id": sid,
                    "split": splits[i],
                    "category": cats[(i + j) % 3],
                    "instruction": f"to the right of the {obj.label}",
                    "scene": scene.id,
                    "gt_mask": f"masks/{sid}.png",
                    "relations": ["right"],
                    "program": {},
                }
            )
    (root / "samples.jsonl").write_text("".join(json.dumps(d) + "\n" for d in lines))
    manifest = {"format": "c2fspace-bench", "version": 1, "seed": 0, "counts": {}}
    (root / "manifest.json").write_text(json.dumps(manifest))
    return root


@pytest.fixture
def scene() -> Scene:
    return synthetic_scene(3)


@pytest.fixture
def tiny_bench(tmp_path: Path) -> Path:
    return write_benchmark(tmp_path / "bench")
