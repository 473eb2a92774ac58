"""S-LSTM (``s-lstm``): Social-LSTM's grid pooling of neighbours' hidden states (Alahi et al., CVPR 2016).

At every encoder and decoder step, each agent i pools the hidden states of the other real agents j into a
``grid_size`` x ``grid_size`` grid of ``cell_size`` metre cells centred on i and aligned with i's t0 heading:

    H_i[m, n, :] = sum_j 1[m, n](R_i^T (p_j - p_i)) h_j,

computed with a one-hot cell assignment [B, N, N, G*G] and one ``einsum`` (no loops over agents); H_i is
flattened, embedded (linear + ReLU) and concatenated to the LSTM input. Deviation from the paper, for the
common interface: the output is not a bivariate Gaussian but displacements with a noise input, trained with
the variety loss (see ``wagdat.baselines.seq2seq``).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from wagdat.baselines.common import rotation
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
    r = rotation(heading)[:, :, None]  # [B, N, 1, 2, 2]
    return (d[..., None, :] @ r).squeeze(-2)


def grid_pool(h: Tensor, pos: Tensor, valid: Tensor, heading: Tensor, grid_size: int, cell_size: float) -> Tensor:
    """Social pooling tensor [B, N, G*G*H] from h [B, N, H], pos [B, N, 2], valid [B, N], heading [B, N]."""
    b, n, hid = h.shape
    g = grid_size
    rel = relative_positions(pos, heading)  # [B, N, N, 2]
    cell = torch.floor(rel / cell_size + g / 2).long()  # [B, N, N, 2]
    inside = ((cell >= 0) & (cell < g)).all(-1)
    not_self = ~torch.eye(n, dtype=torch.bool, device=h.device)
    inside &= valid[:, :, None] & valid[:, None, :] & not_self
    idx = (cell[..., 0] * g + cell[..., 1]).clamp(0, g * g - 1)
    onehot = F.one_hot(idx, g * g).to(h.dtype) * inside[..., None]  # [B, N, N, G*G]
    pooled = torch.einsum("bijc,bjh->bich", onehot, h)  # [B, N, G*G, H]
    return pooled.reshape(b, n, g * g * hid)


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
        return self.pool_embed(grid_pool(h, pos, valid, heading, c.grid_size, c.cell_size))

    def encoder_social(self, h: Tensor, pos: Tensor, valid: Tensor, heading0: Tensor) -> Tensor:
        return self._pool(h, pos, valid, heading0)

    def decoder_social(self, h: Tensor, pos: Tensor, agent_mask: Tensor, heading0: Tensor) -> Tensor:
        return self._pool(h, pos, agent_mask, heading0)
