"""Train the GPS residual refiner on a benchmark's train split.

Superpixels, graphs and positional encodings are computed once per scene and
reused across samples and epochs; each training sample gets a fixed set of
seeded coarse priors (:mod:`.priors`). Training flips the graphs (the centroid
features mirror; SLIC features, the object features and edges do not change)
and the signs of the eigenvector encodings, drops the joint object mask's
features for a share ``object_dropout`` of the graphs (so the no-mask fallback
is seen in training), optimises the focal loss on superpixel labels, and
selects the checkpoint and ``alpha`` on validation IoU (the Total over
categories, as the benchmark reports it). Same data and seed, same weights.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from c2fspace.bench.data.dataset import CATEGORIES, Benchmark, Sample
from c2fspace.core.errors import RefinementError
from c2fspace.core.masks import iou, otsu_select
from c2fspace.core.region import CoarseRegion
from c2fspace.refinement.features import (
    BASE_NODE_FEATURES,
    FLIP_X_COLUMNS,
    FLIP_Y_COLUMNS,
    NODE_FEATURES,
    OBJECT_FEATURES,
    REFERENCE_FEATURES,
    coarse_features,
    coarse_maps,
    pseudo_logits,
    superpixel_targets,
)
from c2fspace.refinement.model import (
    GPSRefiner,
    combine_logits,
    focal_loss,
    soft_iou_loss,
)
from c2fspace.refinement.posenc import random_sign_flip
from c2fspace.refinement.refiner import PreparedImage, RefinerSpec, prepare_image, save_weights
from c2fspace.refinement.superpixels import SuperpixelConfig
from c2fspace.training.config import TrainConfig, train_defaults
from c2fspace.training.priors import (
    PriorConfig,
    PriorReasoner,
    needs_distance,
    perturbed_gt_prior,
    prior_rng,
    symbolic_prior,
)

__all__ = [
    "TrainConfig",
    "train_defaults",
    "TrainResult",
    "Example",
    "train_refiner",
    "build_examples",
    "evaluate",
]


@dataclass(eq=False)
class Example:
    """One (sample, prior) pair reduced to superpixels.

    Attributes:
        scene: key into the prepared-scene table.
        sample_id, category: the sample's.
        coarse_feats: float32 (N, 4) smoothed-map mean/min/max, capped radius.
        pseudo: float32 (N,) pseudo-logits l~.
        targets: float32 (N,) superpixel labels.
        gt_in: float32 (N,) ground-truth pixels per superpixel (for exact pixel IoU).
        gt_area: ground-truth pixels.
        needs_distance: the instruction's flag.
        prior_iou: pixel IoU of the prior's ellipses with the ground truth.
        kind: ``"perturbed_gt"`` or ``"symbolic"``.
        object_feats: float32 (N, 10) the scene's joint object mask features and
            the prior's reference-object features (columns 10-19), or ``None``
            when the model does not read them.
    """

    scene: str
    sample_id: str
    category: str
    coarse_feats: np.ndarray
    pseudo: np.ndarray
    targets: np.ndarray
    gt_in: np.ndarray
    gt_area: float
    needs_distance: bool
    prior_iou: float
    kind: str
    object_feats: np.ndarray | None


@dataclass
class TrainResult:
    """What training produced: the selected model and its record."""

    model: GPSRefiner
    spec: RefinerSpec
    history: list[dict[str, Any]]
    seconds: float


def build_examples(
    samples: list[Sample],
    prepared: dict[str, PreparedImage],
    n_priors: int,
    seed: int,
    prior: PriorConfig,
    superpixels: SuperpixelConfig,
    pe_dim: int,
    progress: Callable[[], None] | None = None,
    objects: bool = False,
    reasoner: PriorReasoner | None = None,
) -> list[Example]:
    """Reduce each sample with ``n_priors`` seeded priors (plus the symbolic one) to examples.

    ``objects`` also computes the object and reference features (columns 10-19).

    ``prepared`` is filled with the scenes it meets (prepared once each).
    A share ``prior.symbolic`` of the priors is ``reasoner``'s region when it
    answers (no reasoner: none); the rest are perturbed ground-truth fits.
    """
    examples: list[Example] = []
    for sample in samples:
        scene = sample.scene
        if sample.scene_id not in prepared:
            prepared[sample.scene_id] = prepare_image(scene.image, superpixels, pe_dim)
        prep = prepared[sample.scene_id]
        gt = sample.gt_mask
        if not gt.any():
            if progress:
                progress()
            continue
        targets = superpixel_targets(prep.index, gt)
        object_mask = scene.object_mask() if objects else None
        gt_in = np.bincount(prep.index.flat, weights=gt.ravel(), minlength=prep.n)
        cents = np.array([o.centroid for o in scene.objects], dtype=np.float64).reshape(-1, 2)
        symbolic = (
            symbolic_prior(reasoner, scene, sample.instruction)
            if reasoner is not None and prior.symbolic > 0
            else None
        )
        needs = needs_distance(sample.instruction, symbolic)
        priors: list[tuple[str, CoarseRegion]] = []
        n_symbolic = int(round(n_priors * prior.symbolic)) if symbolic is not None else 0
        # one symbolic region repeated keeps its share; flips make the copies differ
        priors += [("symbolic", symbolic)] * n_symbolic
        for k in range(n_priors - n_symbolic):
            # k = 0 is the draw the refine-noisy-prior method makes for this seed
            coarse = perturbed_gt_prior(gt, prior_rng(sample.id, seed + k), prior, cents)
            priors.append(("perturbed_gt", coarse))
        for kind, coarse in priors:
            smoothed, radius = coarse_maps(coarse)
            cfeats = coarse_features(prep.index, smoothed, radius)
            ofeats = prep.object_feats(object_mask, smoothed) if objects else None
            examples.append(
                Example(
                    scene=sample.scene_id,
                    sample_id=sample.id,
                    category=sample.category,
                    coarse_feats=cfeats,
                    pseudo=pseudo_logits(cfeats[:, 0]),
                    targets=targets,
                    gt_in=gt_in.astype(np.float32),
                    gt_area=float(gt.sum()),
                    needs_distance=needs,
                    prior_iou=iou(coarse.mask, gt),
                    kind=kind,
                    object_feats=ofeats,
                )
            )
        if progress:
            progress()
    return examples


def _collate(
    batch: list[Example],
    prepared: dict[str, PreparedImage],
    rng: np.random.Generator | None,
    objects: bool = False,
    object_dropout: float = 0.0,
) -> dict[str, Any]:
    """Concatenate examples into one disjoint graph (PyG's batching), with augmentation.

    ``objects`` appends the object and reference features (the 20-column layout);
    with ``rng`` a share ``object_dropout`` of the graphs gets the no-mask
    fallback (zeros) instead. A flip mirrors the centroids and negates the
    signed reference gaps along the flipped axis.
    """
    import torch

    xs, pes, eis, eas, bs = [], [], [], [], []
    offset = 0
    for i, ex in enumerate(batch):
        prep = prepared[ex.scene]
        img = prep.image_feats
        cent = img[:, 3:5].copy()
        pe = prep.pe
        flip_x = flip_y = False
        if rng is not None:
            flip_x = bool(rng.random() < 0.5)
            flip_y = bool(rng.random() < 0.5)
            if flip_x:
                cent[:, 0] = 1.0 - cent[:, 0]
            if flip_y:
                cent[:, 1] = 1.0 - cent[:, 1]
            pe = random_sign_flip(pe, rng)
        flag = np.full((prep.n, 1), float(ex.needs_distance), dtype=np.float32)
        parts = [img[:, :3], ex.coarse_feats, cent, flag]
        if objects:
            if ex.object_feats is None:
                raise RefinementError("examples were built without object features")
            drop = rng is not None and object_dropout > 0 and rng.random() < object_dropout
            if drop:
                ofeats = np.zeros((prep.n, OBJECT_FEATURES + REFERENCE_FEATURES), np.float32)
            else:
                ofeats = ex.object_feats.copy()
                flipped = (FLIP_X_COLUMNS if flip_x else ()) + (FLIP_Y_COLUMNS if flip_y else ())
                ofeats[:, [c - BASE_NODE_FEATURES for c in flipped]] *= -1.0
            parts.append(ofeats)
        xs.append(np.concatenate(parts, axis=1))
        pes.append(pe)
        eis.append(prep.graph.edge_index + offset)
        eas.append(prep.graph.edge_attr)
        bs.append(np.full(prep.n, i, dtype=np.int64))
        offset += prep.n
    return {
        "x": torch.from_numpy(np.concatenate(xs).astype(np.float32)),
        "pe": torch.from_numpy(np.concatenate(pes).astype(np.float32)),
        "edge_index": torch.from_numpy(np.concatenate(eis, axis=1)),
        "edge_attr": torch.from_numpy(np.concatenate(eas)),
        "batch": torch.from_numpy(np.concatenate(bs)),
        "pseudo": torch.from_numpy(np.concatenate([ex.pseudo for ex in batch])),
        "targets": torch.from_numpy(np.concatenate([ex.targets for ex in batch])),
        "counts": torch.from_numpy(
            np.concatenate([prepared[ex.scene].index.counts for ex in batch]).astype(np.float32)
        ),
    }


def _example_iou(prob: np.ndarray, ex: Example, counts: np.ndarray) -> float:
    """Pixel IoU of the Otsu mask of the projected map (computed per superpixel) and the truth."""
    sel = otsu_select(prob, counts)
    inter = float(ex.gt_in[sel].sum())
    union = float(counts[sel].sum()) + ex.gt_area - inter
    return inter / union if union > 0 else 1.0  # the core.masks.iou rule


def evaluate(
    model: GPSRefiner,
    examples: list[Example],
    prepared: dict[str, PreparedImage],
    alphas: tuple[float, ...],
    batch_size: int = 32,
) -> dict[float, dict[str, float]]:
    """Refined pixel IoU (Otsu mask) per alpha: ``{alpha: {category: IoU, "Total": ...}}``.

    Also reports the priors' own IoU under the key ``"prior"`` of each alpha's dict,
    and both figures per kind of prior (``"perturbed_gt:refined"``, ``"perturbed_gt:prior"``, ...).
    """
    import torch

    model.eval()
    ious: dict[float, list[float]] = {a: [] for a in alphas}
    with torch.inference_mode():
        for start in range(0, len(examples), batch_size):
            chunk = examples[start : start + batch_size]
            b = _collate(chunk, prepared, None, model.config.node_features == NODE_FEATURES)
            res = model(b["x"], b["pe"], b["edge_index"], b["edge_attr"], b["batch"])
            sizes = [prepared[ex.scene].n for ex in chunk]
            res_parts = torch.split(res, sizes)
            for ex, r in zip(chunk, res_parts, strict=True):
                counts = prepared[ex.scene].index.counts.astype(np.float64)
                for a in alphas:
                    logit = combine_logits(torch.from_numpy(ex.pseudo), r, a).numpy()
                    prob = 1.0 / (1.0 + np.exp(-logit.astype(np.float64)))
                    ious[a].append(_example_iou(prob, ex, counts))
    out: dict[float, dict[str, float]] = {}
    priors = [ex.prior_iou for ex in examples]
    for a in alphas:
        out[a] = _by_category(examples, ious[a])
        out[a]["prior"] = _by_category(examples, priors)["Total"]
        for kind in ("perturbed_gt", "symbolic"):
            keep = [i for i, ex in enumerate(examples) if ex.kind == kind]
            if keep:
                sub = [examples[i] for i in keep]
                out[a][f"{kind}:refined"] = _by_category(sub, [ious[a][i] for i in keep])["Total"]
                out[a][f"{kind}:prior"] = _by_category(sub, [priors[i] for i in keep])["Total"]
    return out


def _by_category(examples: list[Example], values: list[float]) -> dict[str, float]:
    table: dict[str, float] = {}
    for cat in CATEGORIES:
        vals = [v for ex, v in zip(examples, values, strict=True) if ex.category == cat]
        if vals:
            table[cat] = float(np.mean(vals))
    table["Total"] = float(np.mean(list(table.values()))) if table else 0.0
    return table


def train_refiner(
    config: TrainConfig,
    log: Callable[[str], None] | None = None,
    reasoner: PriorReasoner | None = None,
) -> TrainResult:
    """Train on ``config.data``'s train split, select on val; write ``config.out`` if set.

    ``reasoner`` makes the symbolic priors (``CoarseReasoner(SymbolicBackend())``,
    built by the caller: training does not import ``reasoning``); it is required
    when ``config.prior.symbolic > 0``.
    """
    if config.prior.symbolic > 0 and reasoner is None:
        raise RefinementError(
            f"prior.symbolic is {config.prior.symbolic}: pass a reasoner for the symbolic "
            "priors (CoarseReasoner(SymbolicBackend())) or set prior.symbolic=0"
        )
    import torch
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)  # stdout stays free for the command's JSON

    log = log or (lambda msg: None)
    t_start = time.perf_counter()
    torch.set_num_threads(max(1, config.threads))
    torch.manual_seed(config.seed)
    torch.use_deterministic_algorithms(True, warn_only=True)
    bench = Benchmark(config.data)
    splits = {s: [x for x in bench.samples if x.split == s] for s in ("train", "val")}
    for s, lst in splits.items():
        if config.max_samples is not None:
            splits[s] = lst[: config.max_samples]
        if not splits[s]:
            raise RefinementError(f"{config.data} has no {s} samples; training needs train and val")
    prepared: dict[str, PreparedImage] = {}
    pe_dim = config.model.pe_dim
    use_objects = config.model.node_features == NODE_FEATURES
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
        console=console,
    ) as bar:
        built: dict[str, list[Example]] = {}
        for name, n_priors in (("train", config.priors_per_sample), ("val", config.val_priors)):
            task = bar.add_task(f"superpixels + priors ({name})", total=len(splits[name]))
            built[name] = build_examples(
                splits[name],
                prepared,
                n_priors,
                config.seed,
                config.prior,
                config.superpixels,
                pe_dim,
                lambda task=task: bar.advance(task),
                use_objects,
                reasoner,
            )
    train, val = built["train"], built["val"]
    if not train or not val:
        raise RefinementError("no usable training or validation examples (empty ground truths?)")
    kinds = {k: sum(ex.kind == k for ex in train) for k in ("perturbed_gt", "symbolic")}
    log(
        f"{len(train)} train examples ({kinds}), {len(val)} val examples, {len(prepared)} scenes, "
        f"{time.perf_counter() - t_start:.1f} s to prepare"
    )

    by_sample: dict[str, list[int]] = {}
    for i, ex in enumerate(train):
        by_sample.setdefault(ex.sample_id, []).append(i)
    model = GPSRefiner(config.model)
    opt = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    per_epoch = sum(min(len(v), config.epoch_priors) for v in by_sample.values())
    steps_per_epoch = math.ceil(per_epoch / config.batch_size)
    sched = torch.optim.lr_scheduler.OneCycleLR(
        opt, max_lr=config.lr, total_steps=config.epochs * steps_per_epoch, pct_start=0.1
    )
    rng = np.random.default_rng([config.seed, 1])
    history: list[dict[str, Any]] = []
    best: tuple[float, int, float, dict[str, Any], dict[str, float]] | None = None
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("epoch {task.completed}/{task.total}"),
        TextColumn("{task.fields[status]}"),
        TimeElapsedColumn(),
        console=console,
    ) as bar:
        task = bar.add_task("training", total=config.epochs, status="")
        for epoch in range(1, config.epochs + 1):
            model.train()
            order = _epoch_order(by_sample, config.epoch_priors, rng)
            losses = []
            for start in range(0, len(order), config.batch_size):
                chunk = [train[i] for i in order[start : start + config.batch_size]]
                b = _collate(chunk, prepared, rng, use_objects, config.object_dropout)
                res = model(b["x"], b["pe"], b["edge_index"], b["edge_attr"], b["batch"])
                logits = combine_logits(b["pseudo"], res, config.alpha)
                loss = focal_loss(logits, b["targets"], gamma=config.focal_gamma)
                if config.iou_loss > 0:
                    loss = loss + config.iou_loss * soft_iou_loss(
                        logits, b["targets"], b["counts"], b["batch"], len(chunk)
                    )
                opt.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
                opt.step()
                sched.step()
                losses.append(float(loss.detach()))
            record: dict[str, Any] = {"epoch": epoch, "loss": float(np.mean(losses))}
            if epoch % config.val_every == 0 or epoch == config.epochs:
                scores = evaluate(model, val, prepared, config.alphas)
                a_best = max(config.alphas, key=lambda a: scores[a]["Total"])
                record["val_iou"] = {str(a): scores[a]["Total"] for a in config.alphas}
                record["val_prior_iou"] = scores[a_best]["prior"]
                total = scores[a_best]["Total"]
                if best is None or total > best[0]:
                    best = (total, epoch, a_best, copy.deepcopy(model.state_dict()), scores[a_best])
                log(
                    f"epoch {epoch}: loss {record['loss']:.4f}, val IoU {total:.3f} at alpha "
                    f"{a_best} (prior {scores[a_best]['prior']:.3f})"
                )
            history.append(record)
            bar.update(task, advance=1, status=f"loss {record['loss']:.4f}")
    if best is None:  # unreachable: the last epoch always validates
        raise RefinementError("training ended without a validation score")
    total, epoch, alpha, state, scores = best
    model.load_state_dict(state)
    model.eval()
    seconds = time.perf_counter() - t_start
    meta = {
        "data": str(config.data),
        "manifest": bench.manifest,
        "seed": config.seed,
        "epochs": config.epochs,
        "selected_epoch": epoch,
        "val": scores,
        "train_examples": kinds,
        "train_seconds": round(seconds, 1),
        "config": _config_record(config),
    }
    spec = RefinerSpec(model=config.model, superpixels=config.superpixels, alpha=alpha, meta=meta)
    if config.out is not None:
        save_weights(config.out, model, spec)
        log(f"wrote {config.out} (epoch {epoch}, alpha {alpha}, val IoU {total:.3f})")
    return TrainResult(model=model, spec=spec, history=history, seconds=seconds)


def _epoch_order(by_sample: dict[str, list[int]], k: int, rng: np.random.Generator) -> np.ndarray:
    """Example indices of one epoch: ``k`` priors drawn per sample, shuffled."""
    picks = [rng.choice(idx, size=min(k, len(idx)), replace=False) for idx in by_sample.values()]
    return rng.permutation(np.concatenate(picks))


def _config_record(config: TrainConfig) -> dict[str, Any]:
    d = asdict(config)
    d["data"] = str(config.data)
    d["out"] = str(config.out) if config.out else None
    d["alphas"] = list(config.alphas)
    return d
