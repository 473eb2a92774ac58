"""The recurrent encoder-decoder shared by ``p-lstm``, ``s-lstm`` and ``s-gan``.

Every agent is encoded in its own t0 frame (origin the last position, x axis the last heading) by an LSTM over
its valid history steps (masked steps leave the state unchanged). A decoder LSTM then rolls out T_f
displacements in that frame, each added to the constant-velocity step (t0 speed times dt along the local x
axis), so an untrained model starts at CVM. Randomness is a noise vector z ~ N(0, I) per agent and sample,
fed to the decoder's initial state (``mode="mean"``: z = 0). Subclasses add interaction through three hooks:
pooling during encoding, a context vector after encoding, pooling during decoding.

Training is the variety loss of Social-GAN (Gupta et al. 2018): ``k_train`` samples per agent, the ADE of the
best one over its valid future steps, averaged over agents with a valid future step.

Samples are folded into the batch axis ([B*K, N, ...], sample-major) so that the interaction hooks see the
agents of one scene and one sample index together. Loops run over time steps only, never over agents.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from torch import Tensor, nn

from wagdat.baselines.common import (
    check_kind,
    check_num_samples,
    fit_history,
    local_history_features,
    poses_from_xy,
    resolve_horizon,
    to_local,
    to_world,
)
from wagdat.baselines.mm_mlp import TrainableBaseline, winner_take_all
from wagdat.data.batch import SceneBatch
from wagdat.layout import SPEED, XY
from wagdat.predictor import PredictorInfo, Randomness, SampleMode, scene_generators, scene_normals


@dataclass(frozen=True)
class Seq2SeqConfig:
    """Hyper-parameters of the recurrent baselines.

    Attributes:
        hidden: LSTM state size (64, as in Social-LSTM / Social-GAN).
        embed: size of the input embeddings.
        noise_dim: size of z.
        k_train: samples per agent in the variety loss.
        position_scale: metres per network unit.
    """

    hidden: int = 64
    embed: int = 32
    noise_dim: int = 16
    k_train: int = 6
    position_scale: float = 5.0

    def __post_init__(self) -> None:
        if min(self.hidden, self.embed, self.k_train) < 1 or self.noise_dim < 0:
            raise ValueError("hidden, embed and k_train must be >= 1 and noise_dim >= 0")
        if self.position_scale <= 0:
            raise ValueError(f"position_scale must be > 0, got {self.position_scale}")


def repeat_samples(x: Tensor, k: int) -> Tensor:
    """[B, N, ...] -> [K*B, N, ...], sample-major."""
    return x.unsqueeze(0).expand(k, *x.shape).reshape(k * x.shape[0], *x.shape[1:])


class NoisySeq2Seq(TrainableBaseline, nn.Module):
    """Noise-conditioned LSTM encoder-decoder with interaction hooks.

    Shapes:
        ``rollout``: local positions [B*K, N, T_f, 2] for a batch repeated K times;
        ``predict``: [B, N, K, T_f, 3] world poses.
    """

    registry_name = "seq2seq"
    config_cls: type = Seq2SeqConfig
    encoder_social_dim = 0  # width of what ``encoder_social`` returns
    context_dim = 0  # width of what ``context`` returns
    decoder_social_dim = 0  # width of what ``decoder_social`` returns

    def __init__(self, config: Any, dt: float, history_steps: int, horizon_steps: int, kind: str) -> None:
        super().__init__()
        if dt <= 0 or history_steps < 1 or horizon_steps < 1:
            raise ValueError(f"need dt > 0 and steps >= 1, got dt={dt}, {history_steps}, {horizon_steps}")
        self.config = config
        self.info = PredictorInfo(self.registry_name, check_kind(kind), dt, history_steps, horizon_steps)
        c = config
        self.in_embed = nn.Sequential(nn.Linear(6, c.embed), nn.ReLU())
        self.encoder = nn.LSTMCell(c.embed + self.encoder_social_dim, c.hidden)
        self.init_decoder = nn.Sequential(nn.Linear(c.hidden + self.context_dim + c.noise_dim, c.hidden), nn.Tanh())
        self.step_embed = nn.Sequential(nn.Linear(2, c.embed), nn.ReLU())
        self.decoder = nn.LSTMCell(c.embed + self.decoder_social_dim, c.hidden)
        self.out = nn.Linear(c.hidden, 2)

    def __repr__(self) -> str:
        c = self.config
        return f"{type(self).__name__}(hidden={c.hidden}, noise_dim={c.noise_dim}, T_f={self.info.horizon_steps})"

    # --- construction and checkpoints ---------------------------------------------------------------------
    # --- interaction hooks (no interaction here: P-LSTM) ----------------------------------------------------
    def encoder_social(self, h: Tensor, pos: Tensor, valid: Tensor, heading0: Tensor) -> Tensor | None:
        """Pooled neighbour states [B, N, encoder_social_dim] from h [B, N, H], world pos [B, N, 2], valid [B, N]."""
        return None

    def context(self, h: Tensor, pos0: Tensor, heading0: Tensor, agent_mask: Tensor) -> Tensor | None:
        """A per-agent vector [B, N, context_dim] computed once after encoding."""
        return None

    def decoder_social(self, h: Tensor, pos: Tensor, agent_mask: Tensor, heading0: Tensor) -> Tensor | None:
        """Pooled neighbour states [B, N, decoder_social_dim] during decoding."""
        return None

    # --- forward ------------------------------------------------------------------------------------------
    def encode(self, batch: SceneBatch) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Encoder state h [B, N, H], origin [B, N, 2], heading [B, N], t0 speed [B, N]."""
        c = self.config
        hist, mask = fit_history(batch, self.info.history_steps)
        b, n, t_h, _ = hist.shape
        feats, origin, heading = local_history_features(hist, mask)  # [B, N, T_h, 6]
        feats = feats.clone()
        feats[..., :2] /= c.position_scale
        feats[..., 4] /= c.position_scale
        emb = self.in_embed(feats)  # [B, N, T_h, E]
        h = feats.new_zeros(b * n, c.hidden)
        cell = torch.zeros_like(h)
        for t in range(t_h):
            x = emb[:, :, t]
            social = self.encoder_social(h.view(b, n, -1), hist[:, :, t, XY], mask[:, :, t], heading)
            if social is not None:
                x = torch.cat([x, social], -1)
            h_new, c_new = self.encoder(x.reshape(b * n, -1), (h, cell))
            m = mask[:, :, t].reshape(b * n, 1)
            h, cell = torch.where(m, h_new, h), torch.where(m, c_new, cell)
        return h.view(b, n, -1), origin, heading, hist[:, :, -1, SPEED]

    def rollout(self, batch: SceneBatch, z: Tensor, steps: int) -> tuple[Tensor, Tensor, Tensor]:
        """Decode K samples at once.

        Args:
            batch: B scenes; z: [K*B, N, noise_dim] noise (sample-major); steps: T.

        Returns:
            local positions [K*B, N, T, 2] (metres), origin [B, N, 2], heading [B, N].
        """
        c = self.config
        h_enc, origin, heading, speed = self.encode(batch)
        b, n, _ = h_enc.shape
        k = z.shape[0] // b
        agent_mask = batch.agent_mask
        ctx = self.context(h_enc, origin, heading, agent_mask)
        parts = [h_enc] + ([ctx] if ctx is not None else [])
        h0 = torch.cat(parts, -1)
        h = self.init_decoder(torch.cat([repeat_samples(h0, k), z], -1)).reshape(k * b * n, -1)  # [K*B*N, H]
        cell = torch.zeros_like(h)
        origin_k, heading_k, mask_k = (repeat_samples(x, k) for x in (origin, heading, agent_mask))
        cvm_step = torch.stack([repeat_samples(speed, k) * self.info.dt, torch.zeros_like(origin_k[..., 0])], -1)
        pos = torch.zeros_like(origin_k)  # [K*B, N, 2] local
        last_step = cvm_step
        out = []
        for _ in range(steps):
            x = self.step_embed(last_step / c.position_scale)  # [K*B, N, E]
            social = self.decoder_social(
                h.view(k * b, n, -1), to_world(pos[:, :, None], origin_k, heading_k)[:, :, 0], mask_k, heading_k
            )
            if social is not None:
                x = torch.cat([x, social], -1)
            h, cell = self.decoder(x.reshape(k * b * n, -1), (h, cell))
            last_step = cvm_step + self.out(h).view(k * b, n, 2) * c.position_scale
            pos = pos + last_step
            out.append(pos)
        return torch.stack(out, 2), origin, heading

    def draw_noise(
        self, b: int, n: int, k: int, generator: Randomness, like: Tensor, agent_mask: Tensor | None = None
    ) -> Tensor:
        """``z [K*B, N, noise_dim]`` (sample-major); per-scene generators (``agent_mask`` needed) draw
        ``[K, n_b, noise_dim]`` each, for the scene's real agents (padding holds 0)."""
        d = self.config.noise_dim
        per_scene = scene_generators(generator, b)
        if per_scene is None:
            z = torch.randn(k * b, n, d, generator=generator, dtype=like.dtype, device="cpu")  # type: ignore[arg-type]
            return z.to(like.device)
        if agent_mask is None:
            raise ValueError("per-scene generators need the agent mask")
        mask = agent_mask.bool().cpu()
        z = torch.zeros(k, b, n, d, dtype=like.dtype)
        for i, draw in enumerate(scene_normals(per_scene, mask, lambda c: (k, c, d), like.dtype)):
            z[:, i, mask[i]] = draw
        return z.view(k * b, n, d).to(like.device)

    def variety_loss(self, batch: SceneBatch) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Best-of-``k_train`` ADE; returns it, the local samples [K*B, N, T_f, 2], local truth, future mask."""
        if batch.future is None or batch.future_mask is None:
            raise ValueError("training_loss needs a batch with future and future_mask")
        t_f = self.info.horizon_steps
        if batch.future.shape[2] < t_f:
            raise ValueError(f"batch has {batch.future.shape[2]} future steps, model predicts {t_f}")
        b, n = batch.agent_mask.shape
        k = self.config.k_train
        z = self.draw_noise(b, n, k, None, batch.history)
        local, origin, heading = self.rollout(batch, z, t_f)  # [K*B, N, T_f, 2]
        per_agent = local.view(k, b, n, t_f, 2).permute(1, 2, 0, 3, 4)  # [B, N, K, T_f, 2]
        fut = to_local(batch.future[:, :, :t_f, XY], origin, heading)
        fmask = batch.future_mask[:, :, :t_f] & batch.agent_mask[:, :, None]
        ade, best, has = winner_take_all(per_agent, fut, fmask)
        loss = (ade.gather(-1, best[..., None]).squeeze(-1) * has).sum() / has.sum().clamp(min=1)
        return loss, local, fut, fmask

    def training_loss(self, batch: SceneBatch) -> dict[str, Tensor]:
        """``loss`` = ``variety`` (best-of-k_train ADE, metres)."""
        loss, _, _, _ = self.variety_loss(batch)
        return {"loss": loss, "variety": loss.detach()}

    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: Randomness = None,
        mode: SampleMode = "sample",
    ) -> Tensor:
        """[B, N, K, T_f, 3] world poses; ``mode="mean"``: z = 0 for every sample; padding agents zeros."""
        check_num_samples(num_samples)
        steps = resolve_horizon(horizon_steps, self.info.horizon_steps)
        b, n = batch.agent_mask.shape
        with torch.inference_mode():
            if mode == "mean":
                z = batch.history.new_zeros(num_samples * b, n, self.config.noise_dim)
            else:
                z = self.draw_noise(b, n, num_samples, generator, batch.history, batch.agent_mask)
            local, origin, heading = self.rollout(batch, z, steps)
            local = local.view(num_samples, b, n, steps, 2).permute(1, 2, 0, 3, 4)  # [B, N, K, T, 2]
            xy = to_world(local, origin, heading)
            return poses_from_xy(xy, origin, heading, batch.agent_mask)
