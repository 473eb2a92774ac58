"""Topological and temporal attention on tiny literal graphs."""

from __future__ import annotations

import math

import torch

from wagdat.nn.attention import (
    TemporalAttention,
    TopologicalAttention,
    kernel_attention,
    masked_softmax,
    squared_distances,
)


def test_masked_softmax_rows() -> None:
    logits = torch.tensor([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0], [5.0, -1e4, 2.0]])
    mask = torch.tensor([[True, True, False], [False, False, False], [True, True, True]])
    out = masked_softmax(logits, mask, dim=-1)
    e = math.exp(1.0)
    torch.testing.assert_close(out[0], torch.tensor([1 / (1 + e), e / (1 + e), 0.0]))
    assert bool((out[1] == 0).all())
    torch.testing.assert_close(out[2].sum(), torch.tensor(1.0))
    # Numerically stable for huge energies (row max subtracted).
    big = masked_softmax(torch.tensor([[-1e6, -1e6 - 1.0]]), torch.tensor([[True, True]]), dim=-1)
    torch.testing.assert_close(big, torch.tensor([[1 / (1 + math.exp(-1)), math.exp(-1) / (1 + math.exp(-1))]]))


def test_squared_distances_literal() -> None:
    v = torch.tensor([[[0.0, 0.0], [3.0, 4.0], [1.0, 0.0]]])
    d2 = squared_distances(v)
    torch.testing.assert_close(d2[0], torch.tensor([[0.0, 25.0, 1.0], [25.0, 0.0, 20.0], [1.0, 20.0, 0.0]]))


def _graph():
    # 3 valid nodes + 1 padding node; node 2 not connected to node 0.
    nodes = torch.tensor([[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [9.0, 9.0]]])
    mask = torch.tensor([[True, True, True, False]])
    adj = torch.tensor([[[1, 1, 0, 0], [1, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 0]]], dtype=torch.bool)
    edge_sq = torch.tensor([[[0.5, 1.0, 0.0, 0.0], [2.0, 0.5, 1.0, 0.0], [0.0, 3.0, 0.5, 0.0], [0.0] * 4]])
    return nodes, mask, adj, edge_sq


def test_topological_coefficients_match_hand_computation() -> None:
    nodes, mask, adj, edge_sq = _graph()
    layer = TopologicalAttention(dim=2, heads=1, residual=False)
    with torch.no_grad():
        layer.raw_lambda.fill_(math.log(math.e - 1))  # softplus -> 1
        layer.raw_mu.fill_(math.log(math.e**2 - 1))  # softplus -> 2
        layer.weight.weight.copy_(torch.eye(2))
    out, alpha = layer(nodes, mask, edge_sq, adj)
    # Row of node 0: neighbours {0, 1}: energies 0 + 2*0.5 = 1 and |v0-v1|^2 = 2 -> 2 + 2*1 = 4.
    e0 = torch.tensor([1.0, 4.0])
    a0 = torch.softmax(-e0, 0)
    torch.testing.assert_close(alpha[0, 0, 0, :2], a0)
    assert alpha[0, 0, 0, 2] == 0 and alpha[0, 0, 0, 3] == 0
    # Messages: alpha @ LeakyReLU(W v) with W = I and non-negative inputs.
    torch.testing.assert_close(out[0, 0], a0[0] * nodes[0, 0] + a0[1] * nodes[0, 1])
    # Rows sum to 1 over valid neighbours, the padding row and column are 0, weights in [0, 1].
    torch.testing.assert_close(alpha[0, 0, :3].sum(-1), torch.ones(3))
    assert bool((alpha[0, 0, 3] == 0).all()) and bool((alpha[0, 0, :, 3] == 0).all())
    assert bool(((alpha >= 0) & (alpha <= 1)).all())
    assert bool((out[0, 3] == 0).all())
    # A prior A_ij scales both terms: A_01 = 0.5 halves the energy of the pair (0, 1) to 2.
    prior = torch.ones_like(edge_sq)
    prior[0, 0, 1] = 0.5
    _, alpha_prior = layer(nodes, mask, edge_sq, adj, prior)
    torch.testing.assert_close(alpha_prior[0, 0, 0, :2], torch.softmax(-torch.tensor([1.0, 2.0]), 0))


def test_no_attention_gives_equal_coefficients() -> None:
    nodes, mask, adj, edge_sq = _graph()
    layer = TopologicalAttention(dim=2, heads=2, use_attention=False)
    _, alpha = layer(nodes, mask, edge_sq, adj)
    torch.testing.assert_close(alpha[0, :, 1, :3], torch.full((2, 3), 1 / 3))
    torch.testing.assert_close(alpha[0, :, 0, :2], torch.full((2, 2), 0.5))
    assert layer.raw_lambda is None


def test_topological_permutation_equivariant() -> None:
    torch.manual_seed(1)
    g, n, d = 3, 5, 8
    nodes = torch.randn(g, n, d)
    mask = torch.rand(g, n) > 0.3
    adj = (torch.rand(g, n, n) > 0.4) & mask[:, :, None] & mask[:, None, :]
    adj = adj | (torch.eye(n, dtype=torch.bool) & mask[:, :, None])
    edge_sq = torch.rand(g, n, n) * adj
    layer = TopologicalAttention(dim=d, heads=4)
    out, alpha = layer(nodes, mask, edge_sq, adj)
    perm = torch.randperm(n)
    out_p, alpha_p = layer(nodes[:, perm], mask[:, perm], edge_sq[:, perm][:, :, perm], adj[:, perm][:, :, perm])
    torch.testing.assert_close(out_p, out[:, perm])
    torch.testing.assert_close(alpha_p, alpha[:, :, perm][:, :, :, perm])


def test_temporal_attention_weights() -> None:
    torch.manual_seed(2)
    nodes = torch.randn(2, 3, 4, 8)
    mask = torch.tensor([[[1, 1, 1, 1], [0, 1, 0, 1], [0, 0, 0, 0]], [[1, 0, 0, 0], [1, 1, 1, 0], [0, 0, 1, 1]]]).bool()
    for merge, out_dim in (("mean", 8), ("concat", 24)):
        layer = TemporalAttention(8, heads=3, merge=merge)
        pooled, w = layer(nodes, mask)
        assert pooled.shape == (2, 3, out_dim) and w.shape == (2, 3, 3, 4)
        sums = w.sum(-1)
        torch.testing.assert_close(sums[mask.any(-1)], torch.ones_like(sums[mask.any(-1)]))
        assert bool((w[~mask[:, :, None, :].expand_as(w)] == 0).all())
        assert bool((pooled[0, 2] == 0).all())
    # A single valid step: the pooled vector is that step's.
    pooled, _ = TemporalAttention(8, heads=2)(nodes, mask)
    torch.testing.assert_close(pooled[1, 0], nodes[1, 0, 0])
    # Without attention: the mean over valid steps.
    pooled, _ = TemporalAttention(8, heads=2, use_attention=False)(nodes, mask)
    torch.testing.assert_close(pooled[0, 1], nodes[0, 1, [1, 3]].mean(0))


def test_kernel_attention_matches_autograd_reference_and_gradcheck() -> None:
    gen = torch.Generator().manual_seed(3)
    g, n, h = 3, 5, 4
    node_sq = torch.rand(g, n, n, dtype=torch.float64, generator=gen, requires_grad=True)
    edge_sq = torch.rand(g, n, n, dtype=torch.float64, generator=gen, requires_grad=True)
    lambdas = torch.rand(h, dtype=torch.float64, generator=gen, requires_grad=True)
    mus = torch.rand(h, dtype=torch.float64, generator=gen, requires_grad=True)
    allowed = torch.rand(g, n, n, generator=gen) < 0.6
    allowed[0, 2] = False  # a row with no neighbour: zeros, as masked_softmax gives
    inputs = (node_sq, edge_sq, lambdas, mus)

    def reference(a, b, lam, mu):  # type: ignore[no-untyped-def]
        energy = lam[None, :, None, None] * a[:, None] + mu[None, :, None, None] * b[:, None]
        return masked_softmax(-energy, allowed[:, None].expand(g, h, n, n), dim=-1)

    alpha = kernel_attention(*inputs, allowed)
    torch.testing.assert_close(alpha, reference(*inputs))
    assert torch.all(alpha[0, :, 2] == 0)
    weights = torch.rand(g, h, n, n, dtype=torch.float64, generator=gen)
    grads = torch.autograd.grad((alpha * weights).sum(), inputs)
    expected = torch.autograd.grad((reference(*inputs) * weights).sum(), inputs)
    for got, want in zip(grads, expected, strict=True):
        torch.testing.assert_close(got, want)
    assert torch.autograd.gradcheck(lambda a, b, lam, mu: kernel_attention(a, b, lam, mu, allowed), inputs)
