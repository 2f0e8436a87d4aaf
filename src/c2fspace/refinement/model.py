"""The GPS residual model: local message passing plus global attention over superpixels.

GPS (Rampasek et al., NeurIPS 2022) via ``torch_geometric.nn.GPSConv`` with a
GINE local MPNN that reads the edge features. The network predicts residual
logits ``l_res`` per superpixel; the refined logits are
``l = alpha * l~ + (1 - alpha) * l_res`` with ``l~`` the coarse region's
pseudo-logits (:func:`~c2fspace.refinement.features.pseudo_logits`).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from dataclasses import dataclass

import torch
from torch import nn

from c2fspace.core.errors import RefinementError
from c2fspace.refinement.gps_config import GPSConfig

__all__ = [
    "GPSConfig",
    "GPSRefiner",
    "GraphEncoding",
    "attention_fast_path_off",
    "combine_logits",
    "focal_loss",
    "soft_iou_loss",
]

_FAST_PATH_LOCK = threading.Lock()
_FAST_PATH_USERS = 0
_FAST_PATH_SAVED = True


@contextlib.contextmanager
def attention_fast_path_off() -> Iterator[None]:
    """Run ``nn.MultiheadAttention`` without its inference fast path inside the block.

    In inference mode the fast path is taken, and for one graph GPSConv passes an
    all-False key padding mask, so it runs the slow ``_masked_softmax``: with the
    fast path off the attention goes through ``scaled_dot_product_attention``,
    2.5-3x faster at ~500 nodes with outputs equal within 1e-6
    (``tests/refinement/test_model.py``). The switch is process-global; nested and
    concurrent blocks count their users and the last one out restores the setting.
    """
    global _FAST_PATH_USERS, _FAST_PATH_SAVED
    with _FAST_PATH_LOCK:
        if _FAST_PATH_USERS == 0:
            _FAST_PATH_SAVED = torch.backends.mha.get_fastpath_enabled()
            torch.backends.mha.set_fastpath_enabled(False)
        _FAST_PATH_USERS += 1
    try:
        yield
    finally:
        with _FAST_PATH_LOCK:
            _FAST_PATH_USERS -= 1
            if _FAST_PATH_USERS == 0:
                torch.backends.mha.set_fastpath_enabled(_FAST_PATH_SAVED)


@dataclass(frozen=True)
class GraphEncoding:
    """The image-only part of the network's work on one graph, in eval mode.

    Attributes:
        pe: float (N, hidden // 4), the encoded positional encodings.
        edges: one float (E, hidden) per GPS layer, that layer's GINE edge term
            ``lin(edge_encoder(edge_attr))``.

    Neither depends on the instruction, so a prepared image keeps them and a warm
    refinement skips them (:meth:`GPSRefiner.encode_graph`); ``forward`` with an
    encoding runs the same operations on the same values as without, so its output
    is bit for bit the same.
    """

    pe: torch.Tensor
    edges: tuple[torch.Tensor, ...]


class GPSRefiner(nn.Module):
    """GPS layers over the superpixel graph predicting residual logits.

    ``forward(x, pe, edge_index, edge_attr, batch)`` takes node features
    float (N, F), positional encodings (N, pe_dim), edge_index int64 (2, E), edge
    features (E, F_e) and the graph of each node int64 (N,), and returns the
    residual logits ``l_res`` float (N,). The attention runs without
    ``nn.MultiheadAttention``'s fast path (see :func:`attention_fast_path_off`).
    """

    def __init__(self, config: GPSConfig | None = None) -> None:
        from torch_geometric.nn import GINEConv, GPSConv

        super().__init__()
        self.config = config = config or GPSConfig()
        h = config.hidden
        self.node_encoder = nn.Linear(config.node_features, h - h // 4)
        self.pe_encoder = nn.Sequential(
            nn.BatchNorm1d(config.pe_dim), nn.Linear(config.pe_dim, h // 4)
        )
        self.edge_encoder = nn.Linear(config.edge_features, h)
        self.layers = nn.ModuleList()
        for _ in range(config.layers):
            mlp = nn.Sequential(nn.Linear(h, h), nn.ReLU(), nn.Linear(h, h))
            self.layers.append(
                GPSConv(
                    h,
                    GINEConv(mlp, edge_dim=h),
                    heads=config.heads,
                    dropout=config.dropout,
                    attn_type="multihead",
                    attn_kwargs={"dropout": config.attn_dropout},
                )
            )
        self.head = nn.Sequential(nn.Linear(h, h // 2), nn.ReLU(), nn.Linear(h // 2, 1))

    def encode_graph(self, pe: torch.Tensor, edge_attr: torch.Tensor) -> GraphEncoding:
        """The :class:`GraphEncoding` of one graph's PE float (N, pe_dim) and edge
        features float (E, F_e); eval mode only (BatchNorm uses its running statistics)."""
        if self.training:
            raise RefinementError("encode_graph is for inference: call model.eval() first")
        edges = self.edge_encoder(edge_attr)
        terms = tuple(
            layer.conv.lin(edges) if layer.conv.lin is not None else edges for layer in self.layers
        )
        return GraphEncoding(self.pe_encoder(pe), terms)

    def forward(
        self,
        x: torch.Tensor,
        pe: torch.Tensor,
        edge_index: torch.Tensor,
        edge_attr: torch.Tensor,
        batch: torch.Tensor | None = None,
        encoding: GraphEncoding | None = None,
    ) -> torch.Tensor:
        """Residual logits float (N,); ``encoding`` (one graph in eval mode only) is
        :meth:`encode_graph` of this ``pe`` and ``edge_attr``, computed earlier."""
        with attention_fast_path_off():
            one_graph = batch is None and not self.training
            if encoding is None and one_graph:
                encoding = self.encode_graph(pe, edge_attr)
            if encoding is not None:
                if not one_graph:
                    raise RefinementError("a GraphEncoding is for one graph in eval mode")
                hidden = torch.cat([self.node_encoder(x), encoding.pe], dim=-1)
                for layer, e in zip(self.layers, encoding.edges, strict=True):
                    hidden = _gps_layer_one_graph(layer, hidden, edge_index, e)
            else:
                hidden = torch.cat([self.node_encoder(x), self.pe_encoder(pe)], dim=-1)
                edges = self.edge_encoder(edge_attr)
                for layer in self.layers:
                    hidden = layer(hidden, edge_index, batch, edge_attr=edges)
            return self.head(hidden).squeeze(-1)


def _gps_layer_one_graph(
    layer: nn.Module, x: torch.Tensor, edge_index: torch.Tensor, e: torch.Tensor
) -> torch.Tensor:
    """``GPSConv.forward`` in eval mode for one graph, float (N, h) -> (N, h); ``e`` is
    the layer's GINE edge term float (E, h) (:attr:`GraphEncoding.edges`).

    The same operations in the same order (GINE message ``relu(x_j + lin(e))`` summed
    at the target, ``nn((1 + eps) x + sum)``; attention over all nodes; the three
    norms; dropout is the identity in eval), without what a batch of graphs needs:
    ``to_dense_batch``, an all-False key padding mask and the gather back, nor
    PyG's message-passing dispatch. Outputs equal ``layer(x, edge_index, None,
    edge_attr=edges)`` (``tests/refinement/test_model.py``) in 10-15 % less time
    at ~480 nodes.
    """
    conv = layer.conv
    messages = (x.index_select(0, edge_index[0]) + e).relu()
    summed = torch.zeros_like(x).index_add_(0, edge_index[1], messages)
    local = layer.norm1(conv.nn((1 + conv.eps) * x + summed) + x)
    attended, _ = layer.attn(x[None], x[None], x[None], need_weights=False)
    glob = layer.norm2(attended[0] + x)
    out = local + glob
    return layer.norm3(out + layer.mlp(out))


def combine_logits(pseudo: torch.Tensor, residual: torch.Tensor, alpha: float) -> torch.Tensor:
    """Refined logits ``l = alpha * l~ + (1 - alpha) * l_res`` (same shape as the inputs)."""
    return alpha * pseudo + (1.0 - alpha) * residual


def focal_loss(
    logits: torch.Tensor, targets: torch.Tensor, gamma: float = 2.0, alpha: float = 0.5
) -> torch.Tensor:
    """Binary focal loss (Lin et al. 2017), mean over nodes.

    ``alpha`` weighs the positives (0.5: balanced), ``gamma`` focuses on the hard nodes.
    """
    bce = nn.functional.binary_cross_entropy_with_logits(logits, targets, reduction="none")
    p = torch.sigmoid(logits)
    p_t = p * targets + (1 - p) * (1 - targets)
    a_t = alpha * targets + (1 - alpha) * (1 - targets)
    return (a_t * (1 - p_t) ** gamma * bce).mean()


def soft_iou_loss(
    logits: torch.Tensor,
    targets: torch.Tensor,
    counts: torch.Tensor,
    batch: torch.Tensor,
    n_graphs: int,
) -> torch.Tensor:
    """1 - soft pixel IoU per graph, mean over graphs (a differentiable IoU surrogate).

    Args:
        logits, targets: float (N,) refined logits and superpixel labels.
        counts: float (N,) pixels per superpixel, so the IoU is over pixels.
        batch: int64 (N,) graph of each node.
        n_graphs: number of graphs in the batch.

    A graph with no positive superpixel and no predicted mass scores 0 loss.
    """
    p = torch.sigmoid(logits)
    inter = torch.zeros(n_graphs, dtype=p.dtype).index_add_(0, batch, counts * p * targets)
    total = torch.zeros(n_graphs, dtype=p.dtype).index_add_(0, batch, counts * (p + targets))
    union = total - inter
    return (1.0 - (inter + 1.0) / (union + 1.0)).mean()
