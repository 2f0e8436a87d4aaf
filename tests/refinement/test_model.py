"""Forward shapes of the GPS residual model, the logit mix and the focal loss."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from c2fspace.core.errors import RefinementError
from c2fspace.refinement.features import NODE_FEATURES
from c2fspace.refinement.model import (
    GPSConfig,
    GPSRefiner,
    attention_fast_path_off,
    combine_logits,
    focal_loss,
)


def _random_graph(n: int, rng: np.random.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    src = np.arange(n - 1)
    extra = rng.integers(0, n, size=(2, n))
    extra = extra[:, extra[0] != extra[1]]
    pairs = np.concatenate([np.stack([src, src + 1]), extra], axis=1)
    ei = np.concatenate([pairs, pairs[::-1]], axis=1)
    return torch.from_numpy(ei.astype(np.int64)), torch.rand(ei.shape[1], 3)


@pytest.mark.parametrize("layers", [2, 4])
def test_forward_shapes_single_and_batched(layers):
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    config = GPSConfig(hidden=32, layers=layers, heads=4, pe_dim=6, node_features=NODE_FEATURES)
    model = GPSRefiner(config).eval()
    ei, ea = _random_graph(30, rng)
    out = model(torch.rand(30, NODE_FEATURES), torch.rand(30, 6), ei, ea, None)
    assert out.shape == (30,)
    # two graphs in one batch: node 0..29 graph 0, 30..49 graph 1
    ei2, ea2 = _random_graph(20, rng)
    ei_b = torch.cat([ei, ei2 + 30], dim=1)
    batch = torch.cat([torch.zeros(30, dtype=torch.long), torch.ones(20, dtype=torch.long)])
    out_b = model(
        torch.rand(50, NODE_FEATURES), torch.rand(50, 6), ei_b, torch.cat([ea, ea2]), batch
    )
    assert out_b.shape == (50,)
    assert torch.isfinite(out_b).all()


def _forward_with_fast_path(model: GPSRefiner, x, pe, ei, ea) -> torch.Tensor:
    """The model's forward as before: MultiheadAttention's fast path left on."""
    assert torch.backends.mha.get_fastpath_enabled()
    hidden = torch.cat([model.node_encoder(x), model.pe_encoder(pe)], dim=-1)
    edges = model.edge_encoder(ea)
    for layer in model.layers:
        hidden = layer(hidden, ei, None, edge_attr=edges)
    return model.head(hidden).squeeze(-1)


def test_attention_without_the_fast_path_gives_the_fast_path_output():
    torch.manual_seed(1)
    rng = np.random.default_rng(1)
    model = GPSRefiner(GPSConfig(node_features=NODE_FEATURES)).eval()
    n = 300
    ei, ea = _random_graph(n, rng)
    x, pe = torch.rand(n, NODE_FEATURES), torch.rand(n, 8)
    with torch.inference_mode():
        fast = _forward_with_fast_path(model, x, pe, ei, ea)
        ours = model(x, pe, ei, ea, None)
    torch.testing.assert_close(ours, fast, atol=1e-5, rtol=1e-5)
    assert torch.backends.mha.get_fastpath_enabled(), "the global switch must be restored"


def test_fast_path_switch_counts_nested_users():
    assert torch.backends.mha.get_fastpath_enabled()
    with attention_fast_path_off():
        with attention_fast_path_off():
            assert not torch.backends.mha.get_fastpath_enabled()
        assert not torch.backends.mha.get_fastpath_enabled()
    assert torch.backends.mha.get_fastpath_enabled()


def test_combine_logits_is_the_alpha_mix():
    pseudo, res = torch.tensor([2.0, -1.0]), torch.tensor([0.0, 3.0])
    torch.testing.assert_close(combine_logits(pseudo, res, 0.1), torch.tensor([0.2, 2.6]))
    torch.testing.assert_close(combine_logits(pseudo, res, 1.0), pseudo)


def test_focal_loss_prefers_right_answers_and_down_weights_easy_ones():
    targets = torch.tensor([1.0, 0.0, 1.0])
    right = focal_loss(torch.tensor([3.0, -3.0, 3.0]), targets)
    wrong = focal_loss(torch.tensor([-3.0, 3.0, -3.0]), targets)
    assert right < wrong
    bce = torch.nn.functional.binary_cross_entropy_with_logits(
        torch.tensor([3.0]), torch.tensor([1.0])
    )
    assert focal_loss(torch.tensor([3.0]), torch.tensor([1.0])) < 0.5 * bce


def test_config_validation():
    with pytest.raises(RefinementError):
        GPSConfig(hidden=30, heads=4)
    with pytest.raises(RefinementError):
        GPSConfig(layers=0)


def test_soft_iou_loss_is_one_minus_the_pixel_iou_of_hard_answers():
    from c2fspace.refinement.model import soft_iou_loss

    targets = torch.tensor([1.0, 1.0, 0.0, 0.0, 1.0, 0.0])
    counts = torch.tensor([10.0, 30.0, 20.0, 5.0, 8.0, 8.0])
    batch = torch.tensor([0, 0, 0, 0, 1, 1])
    sure = (targets * 2 - 1) * 30.0  # saturated right answers
    assert float(soft_iou_loss(sure, targets, counts, batch, 2)) < 1e-6
    # graph 0 predicts superpixels 0 and 2: pixel IoU 10 / (10 + 30 + 20)
    half = torch.tensor([30.0, -30.0, 30.0, -30.0, 30.0, -30.0])
    expected = ((1 - 11 / 61) + 0.0) / 2  # the +1 smoothing of both terms
    assert float(soft_iou_loss(half, targets, counts, batch, 2)) == pytest.approx(expected, 1e-5)
    logits = torch.zeros(6, requires_grad=True)
    soft_iou_loss(logits, targets, counts, batch, 2).backward()
    assert (logits.grad[targets == 1] < 0).all() and (logits.grad[targets == 0] > 0).all()


def test_the_one_graph_inference_path_gives_pyg_s_gpsconv_output():
    """Eval with ``batch=None`` runs ``_gps_layer_one_graph``; a batch of one graph runs
    PyG's ``GPSConv`` (``to_dense_batch``, padding mask); the two must agree, also with
    trained-looking norms (random running statistics) and a learnt GINE eps."""
    torch.manual_seed(2)
    rng = np.random.default_rng(2)
    model = GPSRefiner(GPSConfig(node_features=NODE_FEATURES)).eval()
    for module in model.modules():
        if isinstance(module, torch.nn.BatchNorm1d):
            module.running_mean.uniform_(-1, 1)
            module.running_var.uniform_(0.5, 2)
    for layer in model.layers:
        layer.conv.eps = torch.nn.Parameter(torch.tensor([0.3]))
    n = 200
    ei, ea = _random_graph(n, rng)
    x, pe = torch.rand(n, NODE_FEATURES), torch.rand(n, 8)
    with torch.inference_mode():
        ours = model(x, pe, ei, ea, None)
        pyg = model(x, pe, ei, ea, torch.zeros(n, dtype=torch.long))
    torch.testing.assert_close(ours, pyg, atol=1e-5, rtol=1e-5)
    assert (ours - pyg).abs().max() < 1e-4 and ours.std() > 0  # a real output, not constant


def test_a_cached_graph_encoding_gives_the_same_output_bit_for_bit():
    """A warm refinement reuses the image-only encodings (PE and per-layer edge terms);
    the residual logits must be exactly those of a forward pass that computes them."""
    torch.manual_seed(3)
    rng = np.random.default_rng(3)
    model = GPSRefiner(GPSConfig()).eval()
    for module in model.modules():
        if isinstance(module, torch.nn.BatchNorm1d):
            module.running_mean.uniform_(-1, 1)
            module.running_var.uniform_(0.5, 2)
    n = 150
    ei, ea = _random_graph(n, rng)
    pe = torch.rand(n, 8)
    with torch.inference_mode():
        encoding = model.encode_graph(pe, ea)
        assert encoding.pe.shape == (n, 16) and len(encoding.edges) == model.config.layers
        for _ in range(2):  # two instructions on one image: new node features each time
            x = torch.rand(n, GPSConfig().node_features)
            fresh = model(x, pe, ei, ea, None)
            cached = model(x, pe, ei, ea, None, encoding=encoding)
            assert torch.equal(fresh, cached) and fresh.std() > 0
    with pytest.raises(RefinementError, match="one graph"):
        model(x, pe, ei, ea, torch.zeros(n, dtype=torch.long), encoding=encoding)
    with pytest.raises(RefinementError, match="inference"):
        model.train().encode_graph(pe, ea)
