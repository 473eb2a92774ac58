"""MM-MLP (``mm-mlp``): a per-agent multi-modal MLP, the strongest simple baseline.

Each agent's history is put in its own t0 frame (origin the last position, x axis the last heading), flattened
and mapped by an MLP to ``num_modes`` trajectories (and mode logits). With ``residual_to_cvm`` the MLP predicts
offsets from the constant-velocity extrapolation along the local x axis (v = t0 speed), so an untrained model
starts at CVM. No interaction, no context.

Training is winner-take-all: per agent the mode with the lowest ADE over its valid future steps is the winner;
the loss is that ADE (masked future steps excluded, agents without a valid future step ignored) plus
``classification_weight`` times the cross-entropy of the logits against the winner.

``predict(num_samples=K')``: modes sorted by probability (the network's order when ``predict_probs`` is off);
K' <= num_modes gives the K' most probable, K' > num_modes cycles through the sorted modes (sample k is mode
k mod num_modes). ``mode="mean"`` repeats the most probable mode. Deterministic: ``generator`` is unused.
Headings come from the motion between predicted positions.

Shapes: B scenes, N agents, T_h history, T_f horizon, M modes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from wagdat.baselines.common import (
    check_extra,
    check_kind,
    check_num_samples,
    fit_history,
    local_history_features,
    poses_from_xy,
    resolve_horizon,
    to_local,
    to_world,
)
from wagdat.data.batch import SceneBatch
from wagdat.layout import SPEED, XY
from wagdat.predictor import PredictorInfo, Randomness, SampleMode
from wagdat.registry import register_model


def config_from_dict(cls: type, config: dict[str, Any]) -> Any:
    """Build a frozen config dataclass; unknown keys are a ``ValueError`` naming them."""
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(config) - known)
    if unknown:
        raise ValueError(f"unknown {cls.__name__} keys: {', '.join(unknown)} (known: {', '.join(sorted(known))})")
    return cls(**config)


@dataclass(frozen=True)
class MMMLPConfig:
    """MM-MLP hyper-parameters.

    Attributes:
        hidden: width of the hidden layers (256: enough for 20 x T_f x 2 outputs at SUMO scales, trains in seconds).
        layers: number of hidden layers.
        num_modes: M trajectories per agent (20: the K of best-of-20 evaluation).
        predict_probs: also output mode logits (used to rank modes at predict time).
        classification_weight: weight of the cross-entropy of the winner.
        position_scale: metres per unit in the network's inputs and outputs (keeps activations O(1)).
        residual_to_cvm: predict offsets from the constant-velocity extrapolation.
    """

    hidden: int = 256
    layers: int = 3
    num_modes: int = 20
    predict_probs: bool = True
    classification_weight: float = 0.1
    position_scale: float = 10.0
    residual_to_cvm: bool = True

    def __post_init__(self) -> None:
        if self.hidden < 1 or self.layers < 1 or self.num_modes < 1:
            raise ValueError("MMMLPConfig.hidden, layers and num_modes must be >= 1")
        if self.classification_weight < 0 or self.position_scale <= 0:
            raise ValueError("MMMLPConfig.classification_weight must be >= 0 and position_scale > 0")


def winner_take_all(local_pred: Tensor, local_future: Tensor, future_mask: Tensor) -> tuple[Tensor, Tensor, Tensor]:
    """Per-agent ADE of every mode and the winner.

    Args:
        local_pred: [B, N, M, T, 2]; local_future: [B, N, T, 2]; future_mask: [B, N, T].

    Returns:
        ade [B, N, M], best [B, N] (argmin), has_future [B, N].
    """
    err = torch.linalg.vector_norm(local_pred - local_future[:, :, None], dim=-1)  # [B, N, M, T]
    err = torch.where(future_mask[:, :, None], err, torch.zeros_like(err))
    n = future_mask.sum(-1)  # [B, N]
    ade = err.sum(-1) / n.clamp(min=1)[..., None]
    return ade, ade.argmin(-1), n > 0


class TrainableBaseline:
    """``from_config`` / ``config_dict`` / ``extra_state`` shared by the trainable baselines.

    A baseline is built from its config dataclass (``config_cls``) and the data's facts (dt, history and horizon
    steps, kind), which is also all a checkpoint needs beyond the state dict.
    """

    config_cls: type
    config: Any
    info: PredictorInfo

    @classmethod
    def from_config(cls, config: dict[str, Any], extra: dict[str, Any]) -> Any:
        check_extra(extra)
        return cls(  # type: ignore[call-arg]
            config_from_dict(cls.config_cls, config),
            float(extra["dt"]),
            int(extra["history_steps"]),
            int(extra["horizon_steps"]),
            str(extra.get("kind", "vehicle")),
        )

    def config_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self.config)

    def extra_state(self) -> dict[str, Any]:
        i = self.info
        return {"dt": i.dt, "history_steps": i.history_steps, "horizon_steps": i.horizon_steps, "kind": i.kind}


@register_model("mm-mlp")
class MMMLP(TrainableBaseline, nn.Module):
    """Multi-modal per-agent MLP.

    Shapes:
        input: ``SceneBatch`` with history [B, N, T_h, D];
        ``forward``: local trajectories [B, N, M, T_f, 2] and logits [B, N, M];
        ``predict``: [B, N, K, T_f, 3] world poses.
    """

    config_cls: type = MMMLPConfig

    def __init__(self, config: MMMLPConfig, dt: float, history_steps: int, horizon_steps: int, kind: str) -> None:
        super().__init__()
        if dt <= 0 or history_steps < 1 or horizon_steps < 1:
            raise ValueError(f"need dt > 0 and steps >= 1, got dt={dt}, {history_steps}, {horizon_steps}")
        self.config = config
        self.info = PredictorInfo("mm-mlp", check_kind(kind), dt, history_steps, horizon_steps)
        c = config
        in_dim = history_steps * 6
        layers: list[nn.Module] = []
        width = in_dim
        for _ in range(c.layers):
            layers += [nn.Linear(width, c.hidden), nn.LayerNorm(c.hidden), nn.ReLU()]
            width = c.hidden
        self.trunk = nn.Sequential(*layers)
        self.traj_head = nn.Linear(width, c.num_modes * horizon_steps * 2)
        self.prob_head = nn.Linear(width, c.num_modes) if c.predict_probs else None
        self.reset_parameters()

    def reset_parameters(self) -> None:
        for m in self.modules():
            if isinstance(m, nn.Linear):
                nn.init.kaiming_uniform_(m.weight, nonlinearity="relu")
                nn.init.zeros_(m.bias)
        # Small initial offsets: every mode starts near CVM (or the origin), spread a little to break symmetry.
        nn.init.normal_(self.traj_head.weight, std=1e-3)

    def __repr__(self) -> str:
        c = self.config
        return f"MMMLP(hidden={c.hidden}, layers={c.layers}, modes={c.num_modes}, T_f={self.info.horizon_steps})"

    def forward(self, batch: SceneBatch) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Local trajectories [B, N, M, T_f, 2] (metres), logits [B, N, M], origin [B, N, 2], heading [B, N]."""
        c = self.config
        hist, mask = fit_history(batch, self.info.history_steps)
        b, n, t_h, _ = hist.shape
        feats, origin, heading = local_history_features(hist, mask)  # [B, N, T_h, 6]
        feats = feats.clone()
        feats[..., :2] /= c.position_scale
        feats[..., 4] /= c.position_scale
        h = self.trunk(feats.reshape(b, n, t_h * 6))  # [B, N, H]
        t_f, m = self.info.horizon_steps, c.num_modes
        traj = self.traj_head(h).view(b, n, m, t_f, 2) * c.position_scale  # [B, N, M, T_f, 2]
        if c.residual_to_cvm:
            t = torch.arange(1, t_f + 1, dtype=traj.dtype, device=traj.device) * self.info.dt
            speed = hist[:, :, -1, SPEED]  # [B, N]
            cvm_x = speed[:, :, None] * t  # [B, N, T_f]
            traj = traj + torch.stack([cvm_x, torch.zeros_like(cvm_x)], -1)[:, :, None]
        logits = self.prob_head(h) if self.prob_head is not None else traj.new_zeros(b, n, m)
        return traj, logits, origin, heading

    def training_loss(self, batch: SceneBatch) -> dict[str, Tensor]:
        """``loss`` (WTA ADE + weighted CE), ``wta_ade`` (metres), ``ce``."""
        if batch.future is None or batch.future_mask is None:
            raise ValueError("training_loss needs a batch with future and future_mask")
        t_f = self.info.horizon_steps
        if batch.future.shape[2] < t_f:
            raise ValueError(f"batch has {batch.future.shape[2]} future steps, model predicts {t_f}")
        traj, logits, origin, heading = self(batch)
        fut = to_local(batch.future[:, :, :t_f, XY], origin, heading)  # [B, N, T_f, 2]
        fmask = batch.future_mask[:, :, :t_f] & batch.agent_mask[:, :, None]
        ade, best, has = winner_take_all(traj, fut, fmask)
        count = has.sum().clamp(min=1)
        wta = (ade.gather(-1, best[..., None]).squeeze(-1) * has).sum() / count
        if self.prob_head is not None:
            ce = F.cross_entropy(logits[has], best[has], reduction="sum") / count
        else:
            ce = wta.new_zeros(())
        return {"loss": wta + self.config.classification_weight * ce, "wta_ade": wta.detach(), "ce": ce.detach()}

    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: Randomness = None,
        mode: SampleMode = "sample",
    ) -> Tensor:
        """[B, N, K, T_f, 3] world poses: modes by decreasing probability, cycled when K > M."""
        check_num_samples(num_samples)
        steps = resolve_horizon(horizon_steps, self.info.horizon_steps)
        with torch.inference_mode():
            traj, logits, origin, heading = self(batch)
            m = self.config.num_modes
            if self.prob_head is not None:
                order = torch.argsort(logits, dim=-1, descending=True, stable=True)  # [B, N, M]
            else:
                order = torch.arange(m, device=traj.device).expand(*traj.shape[:2], m)
            pick = (
                torch.arange(num_samples, device=traj.device) % m
                if mode == "sample"
                else torch.zeros(num_samples, dtype=torch.long, device=traj.device)
            )
            idx = order[:, :, pick]  # [B, N, K]
            chosen = traj.gather(2, idx[..., None, None].expand(-1, -1, -1, *traj.shape[3:]))[:, :, :, :steps]
            xy = to_world(chosen, origin, heading)  # [B, N, K, T, 2]
            return poses_from_xy(xy, origin, heading, batch.agent_mask)
