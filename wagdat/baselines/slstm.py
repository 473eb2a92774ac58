"""S-LSTM (``s-lstm``): Social-LSTM's grid pooling of neighbours' hidden states (Alahi et al., CVPR 2016).

At every encoder and decoder step, each agent i pools the hidden states of the other real agents j into a
``grid_size`` x ``grid_size`` grid of ``cell_size`` metre cells centred on i and aligned with i's t0 heading:

    H_i[m, n, :] = sum_j 1[m, n](R_i^T (p_j - p_i)) h_j,

H_i is flattened, embedded (linear + ReLU) and concatenated to the LSTM input.

The embedding is computed without building H: with the linear layer's weight split per cell,
W vec(H_i) = sum over the pairs (i, j) inside i's grid of W_cell(i,j) h_j, so the pairs are gathered once
(``grid_pairs``), projected cell by cell (a loop over the G*G cells, never over agents) and summed into their rows
with one ``index_add``. A vehicle has a few neighbours in its grid, so this costs a few small products per agent
where the dense grid costs a [G*G*H -> E] product per agent and step: training 5.2x faster on the SUMO scenes
(RESULTS.md, "The recurrent baselines on SUMO").
``grid_pool`` builds the dense grid: the definition the tests hold the fast form to.

Deviation from the paper, for the common interface: the output is not a bivariate Gaussian but displacements
with a noise input, trained with the variety loss (see ``wagdat.baselines.seq2seq``).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from wagdat.baselines.seq2seq import NoisySeq2Seq, Seq2SeqConfig
from wagdat.registry import register_model


@dataclass(frozen=True)
class SLSTMConfig(Seq2SeqConfig):
    """Seq2seq settings plus the social grid.

    Attributes:
        grid_size: G cells per side.
        cell_size: metres per cell (G * cell_size is the neighbourhood's side: 4 x 4 m = 16 m for vehicles).
    """

    grid_size: int = 4
    cell_size: float = 4.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.grid_size < 1 or self.cell_size <= 0:
            raise ValueError("grid_size must be >= 1 and cell_size > 0")


def relative_positions(pos: Tensor, heading: Tensor) -> Tensor:
    """rel[b, i, j] = R(heading_i)^T (p_j - p_i): [B, N, N, 2] from pos [B, N, 2], heading [B, N]."""
    d = pos[:, None, :, :] - pos[:, :, None, :]  # [B, N(i), N(j), 2]
    c, s = torch.cos(heading)[..., None], torch.sin(heading)[..., None]  # [B, N(i), 1]
    dx, dy = d[..., 0], d[..., 1]
    return torch.stack([c * dx + s * dy, c * dy - s * dx], -1)  # R(heading_i)^T d, written out


def grid_pairs(
    pos: Tensor, valid: Tensor, heading: Tensor, grid_size: int, cell_size: float
) -> tuple[Tensor, Tensor, Tensor]:
    """The pairs of real agents j != i with j inside i's grid, from pos [B, N, 2], valid [B, N], heading [B, N].

    Returns three [P] long tensors: i's flat row ``b * N + i``, j's flat row ``b * N + j`` and j's cell in i's grid
    (``m * G + n``).
    """
    b, n = valid.shape
    g = grid_size
    rel = relative_positions(pos.detach(), heading.detach())  # [B, N, N, 2]; cells carry no gradient
    cell = torch.floor(rel / cell_size + g / 2).long()  # [B, N, N, 2]
    inside = ((cell >= 0) & (cell < g)).all(-1)
    not_self = ~torch.eye(n, dtype=torch.bool, device=pos.device)
    inside &= valid[:, :, None] & valid[:, None, :] & not_self
    bi, ii, jj = inside.nonzero(as_tuple=True)
    ij_cell = cell[bi, ii, jj]  # [P, 2]
    return bi * n + ii, bi * n + jj, ij_cell[:, 0] * g + ij_cell[:, 1]


def grid_pool(h: Tensor, pos: Tensor, valid: Tensor, heading: Tensor, grid_size: int, cell_size: float) -> Tensor:
    """The social pooling tensor itself, [B, N, G*G*H] from h [B, N, H], pos [B, N, 2], valid [B, N], heading [B, N]."""
    b, n, hid = h.shape
    cells = grid_size * grid_size
    rows, src, cell = grid_pairs(pos, valid, heading, grid_size, cell_size)
    pooled = h.new_zeros(b * n * cells, hid).index_add(0, rows * cells + cell, h.reshape(b * n, hid)[src])
    return pooled.view(b, n, cells * hid)


def embed_grid_pool(
    h: Tensor, pos: Tensor, valid: Tensor, heading: Tensor, grid_size: int, cell_size: float, linear: nn.Linear
) -> Tensor:
    """``linear(grid_pool(h, ...))`` [B, N, E] without building the grid (module docstring)."""
    b, n, hid = h.shape
    cells = grid_size * grid_size
    rows, src, cell = grid_pairs(pos, valid, heading, grid_size, cell_size)
    out = linear.bias.expand(b * n, linear.out_features)
    if rows.numel():
        weight = linear.weight.view(linear.out_features, cells, hid)  # [E, G*G, H]
        order = torch.argsort(cell, stable=True)
        counts = torch.bincount(cell, minlength=cells).tolist()
        h_src = h.reshape(b * n, hid)[src[order]]  # [P, H], grouped by cell
        # one product per occupied cell (a loop over the G*G cells)
        parts = [part @ weight[:, c].T for c, part in enumerate(h_src.split(counts)) if counts[c]]
        out = out.index_add(0, rows[order], torch.cat(parts))
    return out.view(b, n, -1)


@register_model("s-lstm")
class SLSTM(NoisySeq2Seq):
    """Social-LSTM with grid pooling in the encoder and the decoder (see the module docstring)."""

    registry_name = "s-lstm"
    config_cls = SLSTMConfig

    def __init__(self, config: SLSTMConfig, dt: float, history_steps: int, horizon_steps: int, kind: str) -> None:
        self.encoder_social_dim = self.decoder_social_dim = config.embed
        super().__init__(config, dt, history_steps, horizon_steps, kind)
        self.pool_embed = nn.Sequential(nn.Linear(config.grid_size**2 * config.hidden, config.embed), nn.ReLU())

    def _pool(self, h: Tensor, pos: Tensor, valid: Tensor, heading: Tensor) -> Tensor:
        c = self.config
        # pool_embed stays Sequential(Linear, ReLU), the checkpoints' keys; its Linear runs through embed_grid_pool
        linear, act = self.pool_embed
        assert isinstance(linear, nn.Linear)
        return act(embed_grid_pool(h, pos, valid, heading, c.grid_size, c.cell_size, linear))

    def encoder_social(self, h: Tensor, pos: Tensor, valid: Tensor, heading0: Tensor) -> Tensor:
        return self._pool(h, pos, valid, heading0)

    def decoder_social(self, h: Tensor, pos: Tensor, agent_mask: Tensor, heading0: Tensor) -> Tensor:
        return self._pool(h, pos, agent_mask, heading0)
