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
        adj = adjacency[:, None]  # [G, 1, N, N]
        if self.use_attention:
            energy = self.lambdas[None, :, None, None] * squared_distances(nodes)[:, None] + (
                self.mus[None, :, None, None] * edge_sq[:, None]
            )  # [G, H, N, N]
            if prior is not None:
                energy = energy * prior[:, None]
            logits = -energy
        else:
            logits = nodes.new_zeros(g, self.heads, n, n)
        alpha = masked_softmax(logits, adj.expand(g, self.heads, n, n), dim=-1)  # [G, H, N, N]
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
