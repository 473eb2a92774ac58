"""Graph double-attention encoder: K rounds of topological attention per step, then temporal attention."""

from __future__ import annotations

import torch
from torch import Tensor, nn

from wagdat.nn.attention import TemporalAttention, TopologicalAttention


class GDATEncoder(nn.Module):
    """Encode one graph sequence (history or future) into one vector per agent.

    The same ``gdat_rounds`` topological layers run on every step's graph (weights shared across steps; the B
    scenes x T steps graphs form one batch of B*T graphs), then the temporal attention pools each agent's steps.

    Args:
        dim: node size D.
        heads: topological heads.
        rounds: K.
        residual: see ``TopologicalAttention``.
        temporal_heads, temporal_merge: see ``TemporalAttention``.
        use_attention: ``False`` for the "w/o attention" ablation (both layers).
        negative_slope: LeakyReLU slope.

    Shapes:
        nodes [B, N, T, D], mask [B, N, T], edge_sq and adjacency [B*T, N, N], prior [B*T, N, N] or None
        -> pooled [B, N, out_dim]; ``last_attention`` holds the topological weights ``[B, T, H, N, N]`` per round
        and the temporal weights ``[B, N, H_t, T]`` of the last call (detached).
    """

    def __init__(
        self,
        dim: int = 64,
        heads: int = 4,
        rounds: int = 2,
        residual: bool = True,
        temporal_heads: int = 1,
        temporal_merge: str = "mean",
        use_attention: bool = True,
        negative_slope: float = 0.2,
    ) -> None:
        super().__init__()
        self.layers = nn.ModuleList(
            TopologicalAttention(dim, heads, residual, use_attention, negative_slope) for _ in range(rounds)
        )
        self.temporal = TemporalAttention(dim, temporal_heads, temporal_merge, use_attention, negative_slope)
        self.out_dim = self.temporal.out_dim
        self.last_attention: dict[str, Tensor | list[Tensor]] = {}

    def forward(
        self, nodes: Tensor, mask: Tensor, edge_sq: Tensor, adjacency: Tensor, prior: Tensor | None = None
    ) -> Tensor:
        b, n, t, d = nodes.shape
        v = nodes.transpose(1, 2).reshape(b * t, n, d)  # [B*T, N, D]
        mask_t = mask.transpose(1, 2).reshape(b * t, n)  # [B*T, N]
        topo: list[Tensor] = []
        with torch.profiler.record_function("gdat"):
            for layer in self.layers:
                v, alpha = layer(v, mask_t, edge_sq, adjacency, prior)
                topo.append(alpha.detach().view(b, t, *alpha.shape[1:]))  # [B, T, H, N, N]
        v = v.view(b, t, n, d).transpose(1, 2)  # [B, N, T, D]
        with torch.profiler.record_function("temporal_attention"):
            pooled, weights = self.temporal(v, mask)
        self.last_attention = {"topological": topo, "temporal": weights.detach()}
        return pooled
