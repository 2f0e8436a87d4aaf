"""Laplacian eigenvector positional encodings of the superpixel graph (GPS's PE).

The encoding of node ``i`` is row ``i`` of the ``k`` eigenvectors of the
symmetric normalised Laplacian ``I - D^-1/2 A D^-1/2`` with the smallest
non-trivial eigenvalues (the first, constant-like one is skipped), float32 (N, k).
Eigenvectors are defined up to sign, so training flips their signs at random
(:func:`random_sign_flip`); at inference each eigenvector's sign is fixed
(largest-magnitude entry positive) so the encoding is deterministic. Graphs with
``N <= k`` are padded with zeros. Small graphs use dense LAPACK; larger ones
ARPACK in shift-invert mode with a fixed start vector, which is single-threaded
and so does not suffer from BLAS threads competing on a busy 2-core machine.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from c2fspace.core.errors import RefinementError

if TYPE_CHECKING:
    import scipy.sparse

__all__ = ["laplacian_pe", "normalised_laplacian", "random_sign_flip"]

_DENSE_LIMIT = 64


def laplacian_pe(edge_index: np.ndarray, n: int, k: int = 8) -> np.ndarray:
    """Laplacian eigenvector PE of an undirected graph: float32 (n, k).

    Args:
        edge_index: int64 (2, E), symmetric, no self loops.
        n: number of nodes.
        k: number of eigenvectors.
    """
    import scipy.linalg
    import scipy.sparse.linalg

    if k < 1 or n < 1:
        raise RefinementError(f"need k >= 1 and n >= 1, got k={k}, n={n}")
    lap = normalised_laplacian(edge_index, n)
    m = min(k + 1, n)
    if n <= _DENSE_LIMIT:
        _, vecs = scipy.linalg.eigh(lap.toarray(), subset_by_index=[0, m - 1], driver="evr")
    else:
        v0 = np.linspace(1.0, 2.0, n)  # fixed start: same graph, same answer
        vals, vecs = scipy.sparse.linalg.eigsh(lap, k=m, sigma=-1e-3, which="LM", v0=v0)
        vecs = vecs[:, np.argsort(vals)]
    rows = np.argmax(np.abs(vecs), axis=0)
    vecs = vecs * np.sign(vecs[rows, np.arange(vecs.shape[1])])[None, :]
    pe = np.zeros((n, k), dtype=np.float32)
    useful = vecs[:, 1:m]
    pe[:, : useful.shape[1]] = useful
    return pe


def normalised_laplacian(edge_index: np.ndarray, n: int) -> scipy.sparse.csc_matrix:
    """``I - D^-1/2 A D^-1/2`` of an undirected graph as a float64 (n, n) CSC matrix.

    ``edge_index`` int64 (2, E) lists each edge in both directions; duplicates count
    once and self loops are ignored. Built in one step from the edge list (an isolated
    node keeps its 1 on the diagonal), not by sparse products: the same values, a
    fraction of the time at ~500 nodes.
    """
    import scipy.sparse

    edge_index = np.asarray(edge_index, dtype=np.int64)
    keys = np.unique(edge_index[0] * n + edge_index[1])
    src, dst = keys // n, keys % n
    off = src != dst
    src, dst = src[off], dst[off]
    deg = np.bincount(src, minlength=n).astype(np.float64)
    inv_sqrt = np.where(deg > 0, 1.0 / np.sqrt(np.maximum(deg, 1e-12)), 0.0)
    diag = np.arange(n)
    rows = np.concatenate([src, diag])
    cols = np.concatenate([dst, diag])
    values = np.concatenate([-(inv_sqrt[src] * inv_sqrt[dst]), np.ones(n)])
    return scipy.sparse.csc_matrix((values, (rows, cols)), shape=(n, n))


def random_sign_flip(pe: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Flip the sign of each eigenvector column at random (training augmentation)."""
    signs = rng.choice(np.array([-1.0, 1.0], dtype=np.float32), size=pe.shape[1])
    return (pe * signs[None, :]).astype(np.float32)
