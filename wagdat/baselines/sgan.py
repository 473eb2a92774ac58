"""S-GAN (``s-gan``): a Social-GAN-style generative interaction baseline (Gupta et al., CVPR 2018).

What is implemented:

- generator: the per-agent LSTM encoder of ``wagdat.baselines.seq2seq``; Social-GAN's **pooling module**: for
  each agent i, an MLP of [relative position of j in i's t0 frame, h_j] for every real agent j (i included),
  max-pooled over j; the decoder's initial state from [h_i, pooled_i, z], z ~ N(0, I); an LSTM decoder;
- the **variety loss** (best of ``k_train``), always;
- optionally (``adversarial_weight > 0``) an **adversarial loss** with an LSTM discriminator over the agent's
  history and future displacements in its own frame. One optimiser trains both players: the discriminator's
  BCE is computed on detached fake trajectories (it reaches only the discriminator), the generator's
  adversarial term through a copy of the discriminator with detached parameters (it reaches only the
  generator). With ``adversarial_weight = 0`` (the default: best-of-K metrics gain little from it and it slows
  training) no discriminator is built.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.func import functional_call

from wagdat.baselines.common import fit_history, local_history_features
from wagdat.baselines.seq2seq import NoisySeq2Seq, Seq2SeqConfig
from wagdat.baselines.slstm import relative_positions
from wagdat.data.batch import SceneBatch
from wagdat.registry import register_model


@dataclass(frozen=True)
class SGANConfig(Seq2SeqConfig):
    """Seq2seq settings plus the pooling module and the adversarial term.

    Attributes:
        pool_dim: width of the pooled vector (Social-GAN: bottleneck).
        adversarial_weight: weight of the generator's adversarial loss (0: variety loss only, no discriminator).
    """

    pool_dim: int = 64
    adversarial_weight: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.pool_dim < 1 or self.adversarial_weight < 0:
            raise ValueError("pool_dim must be >= 1 and adversarial_weight >= 0")


class TrajectoryDiscriminator(nn.Module):
    """LSTM over displacements [B, N, T, 2] (local frame, network units) with a mask [B, N, T]; logits [B, N]."""

    def __init__(self, embed: int, hidden: int) -> None:
        super().__init__()
        self.embed = nn.Sequential(nn.Linear(3, embed), nn.ReLU())
        self.lstm = nn.LSTMCell(embed, hidden)
        self.head = nn.Sequential(nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, steps: Tensor, mask: Tensor) -> Tensor:
        b, n, t, _ = steps.shape
        x = self.embed(torch.cat([steps * mask[..., None], mask[..., None].to(steps.dtype)], -1))  # [B, N, T, E]
        h = steps.new_zeros(b * n, self.lstm.hidden_size)
        c = torch.zeros_like(h)
        for i in range(t):
            h_new, c_new = self.lstm(x[:, :, i].reshape(b * n, -1), (h, c))
            m = mask[:, :, i].reshape(b * n, 1)
            h, c = torch.where(m, h_new, h), torch.where(m, c_new, c)
        return self.head(h).view(b, n)


@register_model("s-gan")
class SGAN(NoisySeq2Seq):
    """Social-GAN-style generator (and optional discriminator); see the module docstring."""

    registry_name = "s-gan"
    config_cls = SGANConfig

    def __init__(self, config: SGANConfig, dt: float, history_steps: int, horizon_steps: int, kind: str) -> None:
        self.context_dim = config.pool_dim
        super().__init__(config, dt, history_steps, horizon_steps, kind)
        self.pool_mlp = nn.Sequential(
            nn.Linear(2 + config.hidden, config.pool_dim), nn.ReLU(), nn.Linear(config.pool_dim, config.pool_dim)
        )
        self.discriminator = (
            TrajectoryDiscriminator(config.embed, config.hidden) if config.adversarial_weight > 0 else None
        )

    def context(self, h: Tensor, pos0: Tensor, heading0: Tensor, agent_mask: Tensor) -> Tensor:
        """Max-pooled MLP([rel_ij, h_j]) over real agents j: [B, N, pool_dim] (zeros for padding agents)."""
        b, n, hid = h.shape
        rel = relative_positions(pos0, heading0) / self.config.position_scale  # [B, N, N, 2]
        pair = torch.cat([rel, h[:, None].expand(b, n, n, hid)], -1)  # [B, N(i), N(j), 2 + H]
        e = self.pool_mlp(pair)  # [B, N, N, P]
        ok = agent_mask[:, :, None] & agent_mask[:, None, :]  # [B, N, N]
        e = torch.where(ok[..., None], e, torch.full_like(e, float("-inf")))
        pooled = e.amax(2)
        return torch.where(agent_mask[..., None], pooled, torch.zeros_like(pooled))

    def training_loss(self, batch: SceneBatch) -> dict[str, Tensor]:
        """``loss`` = variety + adversarial_weight * adv_g (+ adv_d, reaching only the discriminator)."""
        variety, local, fut, fmask = self.variety_loss(batch)
        out: dict[str, Any] = {"variety": variety.detach()}
        if self.discriminator is None:
            out["loss"] = variety
            return out
        c = self.config
        b, n = batch.agent_mask.shape
        hist, hmask = fit_history(batch, self.info.history_steps)
        feats, _, _ = local_history_features(hist, hmask)
        hist_xy = feats[..., :2]  # [B, N, T_h, 2] local
        hist_steps = torch.cat([torch.zeros_like(hist_xy[:, :, :1]), hist_xy[:, :, 1:] - hist_xy[:, :, :-1]], 2)
        hist_steps = hist_steps * (hmask & torch.roll(hmask, 1, 2))[..., None]

        def steps_of(future_xy: Tensor) -> Tensor:
            prev = torch.cat([torch.zeros_like(future_xy[:, :, :1]), future_xy[:, :, :-1]], 2)
            return torch.cat([hist_steps, future_xy - prev], 2) / c.position_scale

        mask = torch.cat([hmask, fmask], 2)
        fake = local[:b]  # the first of the k_train samples: [B, N, T_f, 2]
        real_logit = self.discriminator(steps_of(fut), mask)
        fake_logit = self.discriminator(steps_of(fake.detach()), mask)
        frozen = {k: v.detach() for k, v in self.discriminator.named_parameters()}
        gen_logit = functional_call(self.discriminator, frozen, (steps_of(fake), mask))
        real = batch.agent_mask & fmask.any(-1)
        count = real.sum().clamp(min=1)

        def bce(logit: Tensor, target: float) -> Tensor:
            full = F.binary_cross_entropy_with_logits(logit, torch.full_like(logit, target), reduction="none")
            return (full * real).sum() / count

        adv_d = bce(real_logit, 1.0) + bce(fake_logit, 0.0)
        adv_g = bce(gen_logit, 1.0)
        out.update(loss=variety + c.adversarial_weight * adv_g + adv_d, adv_g=adv_g.detach(), adv_d=adv_d.detach())
        return out
