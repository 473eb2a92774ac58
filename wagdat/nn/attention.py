"""The two attention layers of the graph double-attention network.

Topological attention (one round of message passing on one graph per step)::

    alpha^h_ij = exp(-A_ij (lambda_h |v_i - v_j|^2 + mu_h |e_ij|^2)) / sum_{k in N(i) u {i}} (same for k)
    v_i'       = ||_h  sum_j f_act(alpha^h_ij W^h v_j)

with learnable positive ``lambda_h = softplus(.)``, ``mu_h = softplus(.)`` per head, heads concatenated.
Because ``alpha >= 0`` and LeakyReLU is positively homogeneous, ``f_act(alpha W v) = alpha f_act(W v)``: the sum
is the batched matrix product ``alpha @ f_act(W v)``, exact and dense over the padded nodes (masked).
The normalisation is a masked softmax of the negative energy (the row maximum is subtracted before ``exp``).

Temporal attention (per agent, over its valid steps)::

    a^h_t = softmax_t(f_act(v_t . w_h)),   u = merge_h(sum_t a^h_t v_t)      (merge: mean or concat)
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.autograd.function import once_differentiable

_MASKED = -1e30  # a finite "minus infinity": rows with no valid entry stay NaN-free


def masked_softmax(logits: Tensor, mask: Tensor, dim: int) -> Tensor:
    """Softmax over ``dim`` restricted to ``mask``; exactly 0 outside it and on rows with no valid entry."""
    logits = logits.masked_fill(~mask, _MASKED)
    out = torch.softmax(logits, dim=dim)  # subtracts the row max internally
    return out * mask


def squared_distances(v: Tensor) -> Tensor:
    """``|v_i - v_j|^2`` for every pair: ``v [G, N, D]`` -> ``[G, N, N]`` (diagonal exactly 0, never negative)."""
    sq = (v * v).sum(-1)  # [G, N]
    d2 = sq[:, :, None] + sq[:, None, :] - 2 * v @ v.transpose(1, 2)
    eye = torch.eye(v.shape[1], dtype=torch.bool, device=v.device)
    return d2.clamp_min(0).masked_fill(eye, 0.0)


class _KernelAttention(torch.autograd.Function):
    """``masked_softmax(-(lambda_h node_sq + mu_h edge_sq), allowed)`` over the last axis, for every head at once,
    with a hand-written backward pass.

    Written out with autograd, the [G, H, N, N] energy took seven passes forward (two products, a sum, a negation,
    the mask, the softmax, the row mask) and as many backward, with their intermediates kept; here it is four
    forward (one product, one fused multiply-add, the mask, the softmax; the empty rows' fill touches them alone
    through a broadcast mask) and the softmax's fused backward plus two matrix products, which give the gradients
    of both inputs and of both coefficient vectors: about half the layer's time forward + backward on the CPU
    (measured over 160 graphs of 60 nodes, 4 heads).
    """

    @staticmethod
    def forward(ctx, node_sq: Tensor, edge_sq: Tensor, lambdas: Tensor, mus: Tensor, allowed: Tensor) -> Tensor:  # type: ignore[override]
        heads = lambdas.shape[0]
        logits = torch.mul(node_sq[:, None], -lambdas.view(1, heads, 1, 1))  # [G, H, N, N]
        logits.addcmul_(edge_sq[:, None], mus.view(1, heads, 1, 1), value=-1.0)
        logits.masked_fill_(~allowed[:, None], _MASKED)
        alpha = torch.softmax(logits, dim=-1)
        del logits
        alpha.masked_fill_(~allowed.any(-1)[:, None, :, None], 0.0)  # rows with no valid entry: 0, not uniform
        ctx.save_for_backward(alpha, node_sq, edge_sq, lambdas, mus)
        return alpha

    @staticmethod
    @once_differentiable  # no second derivatives: nothing here needs them
    def backward(ctx, grad_alpha: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor, None]:  # type: ignore[override]
        alpha, node_sq, edge_sq, lambdas, mus = ctx.saved_tensors
        g, h, n, _ = alpha.shape
        # d logits; 0 wherever alpha is 0 (masked entries, empty rows), so no gradient leaks through the mask.
        d_logits = torch._softmax_backward_data(grad_alpha.contiguous(), alpha, -1, alpha.dtype).view(g, h, n * n)
        # logits = -(lambda_h node_sq + mu_h edge_sq): both inputs' gradients in one product over the heads, both
        # coefficients' in one product over the pairs.
        d_pairs = torch.matmul(torch.stack([lambdas, mus]), d_logits).neg_().view(g, 2, n, n)  # [G, 2, N, N]
        pairs = torch.stack([node_sq, edge_sq], dim=-1).view(g, n * n, 2)
        d_coef = torch.bmm(d_logits, pairs).sum(0).neg_()  # [H, 2]
        return d_pairs[:, 0], d_pairs[:, 1], d_coef[:, 0], d_coef[:, 1], None


def kernel_attention(node_sq: Tensor, edge_sq: Tensor, lambdas: Tensor, mus: Tensor, allowed: Tensor) -> Tensor:
    """The topological attention's coefficients.

    Args:
        node_sq, edge_sq: [G, N, N] ``|v_i - v_j|^2`` and ``|e_ij|^2``.
        lambdas, mus: [H] positive scales.
        allowed: [G, N, N] bool, the neighbours of each i.

    Returns:
        [G, H, N, N]: ``softmax_j(-(lambda_h node_sq + mu_h edge_sq))`` over the allowed j, exactly 0 elsewhere and
        on rows with no allowed entry (as ``masked_softmax``).
    """
    return _KernelAttention.apply(node_sq, edge_sq, lambdas, mus, allowed)


class TopologicalAttention(nn.Module):
    """One GDAT round over G independent graphs of N (padded) nodes.

    Args:
        dim: node size D (in and out).
        heads: H, each producing D / H, concatenated.
        residual: ``LayerNorm(v + message)`` (our deviation from the paper; see ``GraphConfig``).
        use_attention: ``False`` gives equal coefficients over the neighbours (the "w/o attention" ablation).
        negative_slope: LeakyReLU slope.

    Shapes:
        nodes [G, N, D], node_mask [G, N], edge_sq [G, N, N] (``|e_ij|^2``), adjacency [G, N, N] bool
        (must include i itself for valid i), prior [G, N, N] optional ``A_ij`` (default 1)
        -> nodes [G, N, D] (zeros at masked nodes), alpha [G, H, N, N].
    """

    def __init__(
        self, dim: int = 64, heads: int = 4, residual: bool = True, use_attention: bool = True, negative_slope=0.2
    ) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"dim {dim} not divisible by heads {heads}")
        self.dim, self.heads, self.residual, self.use_attention = dim, heads, residual, use_attention
        self.negative_slope = negative_slope
        self.weight = nn.Linear(dim, dim, bias=False)  # the H heads' W^h stacked
        # Without attention the coefficients are equal and (lambda, mu) would be unused parameters.
        self.raw_lambda = nn.Parameter(torch.empty(heads)) if use_attention else None
        self.raw_mu = nn.Parameter(torch.empty(heads)) if use_attention else None
        self.norm = nn.LayerNorm(dim) if residual else None
        self.reset_parameters()

    def reset_parameters(self) -> None:
        self.weight.reset_parameters()
        # Spread the heads' initial scales over a decade so they start as different "radii" of attention.
        init = torch.linspace(-2.0, 0.5, self.heads)
        if self.raw_lambda is not None and self.raw_mu is not None:
            with torch.no_grad():
                self.raw_lambda.copy_(init)
                self.raw_mu.copy_(init.flip(0))
        if self.norm is not None:
            self.norm.reset_parameters()

    @property
    def lambdas(self) -> Tensor:
        """[H] positive node-distance scales (``softplus`` of the raw parameters)."""
        assert self.raw_lambda is not None, "no attention parameters in the equal-coefficient ablation"
        return F.softplus(self.raw_lambda)

    @property
    def mus(self) -> Tensor:
        """[H] positive edge-norm scales."""
        assert self.raw_mu is not None, "no attention parameters in the equal-coefficient ablation"
        return F.softplus(self.raw_mu)

    def forward(
        self, nodes: Tensor, node_mask: Tensor, edge_sq: Tensor, adjacency: Tensor, prior: Tensor | None = None
    ) -> tuple[Tensor, Tensor]:
        g, n, d = nodes.shape
        if self.use_attention:
            node_sq = squared_distances(nodes)  # [G, N, N]
            if prior is not None:  # A_ij (lambda |v_i - v_j|^2 + mu |e_ij|^2), the prior folded into both terms
                node_sq, edge_sq = node_sq * prior, edge_sq * prior
            alpha = kernel_attention(node_sq, edge_sq, self.lambdas, self.mus, adjacency)  # [G, H, N, N]
        else:
            logits = nodes.new_zeros(g, self.heads, n, n)
            alpha = masked_softmax(logits, adjacency[:, None].expand(g, self.heads, n, n), dim=-1)
        values = F.leaky_relu(self.weight(nodes), self.negative_slope)  # [G, N, D]
        values = values.view(g, n, self.heads, d // self.heads).transpose(1, 2)  # [G, H, N, D/H]
        message = (alpha @ values).transpose(1, 2).reshape(g, n, d)  # [G, N, D]
        out = self.norm(nodes + message) if self.norm is not None else message
        return torch.where(node_mask[..., None], out, torch.zeros_like(out)), alpha

    def __repr__(self) -> str:
        return f"{type(self).__name__}(dim={self.dim}, heads={self.heads}, residual={self.residual})"


class TemporalAttention(nn.Module):
    """Pool each agent's per-step node vectors into one, by attention over its valid steps.

    Args:
        dim: node size D.
        heads: H score vectors ``w_h``.
        merge: ``"mean"`` (output D) or ``"concat"`` (output H * D).
        use_attention: ``False`` gives equal weights over the valid steps.

    Shapes:
        nodes [B, N, T, D], mask [B, N, T] -> pooled [B, N, out_dim] (zeros when no step is valid),
        weights [B, N, H, T].
    """

    def __init__(
        self, dim: int = 64, heads: int = 1, merge: str = "mean", use_attention: bool = True, negative_slope=0.2
    ) -> None:
        super().__init__()
        self.dim, self.heads, self.merge, self.use_attention = dim, heads, merge, use_attention
        self.negative_slope = negative_slope
        self.score = nn.Linear(dim, heads, bias=False) if use_attention else None
        self.out_dim = dim * heads if merge == "concat" else dim

    def forward(self, nodes: Tensor, mask: Tensor) -> tuple[Tensor, Tensor]:
        b, n, t, d = nodes.shape
        if self.score is not None:
            logits = F.leaky_relu(self.score(nodes), self.negative_slope).transpose(2, 3)  # [B, N, H, T]
        else:
            logits = nodes.new_zeros(b, n, self.heads, t)
        weights = masked_softmax(logits, mask[:, :, None, :].expand(b, n, self.heads, t), dim=-1)
        pooled = weights @ nodes  # [B, N, H, D]
        out = pooled.mean(2) if self.merge == "mean" else pooled.reshape(b, n, self.heads * d)
        return out, weights

    def __repr__(self) -> str:
        return f"{type(self).__name__}(dim={self.dim}, heads={self.heads}, merge={self.merge!r})"
