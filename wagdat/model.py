"""Social-WaGDAT: interaction-aware trajectory prediction via a Wasserstein graph double-attention network.

The data flow of one batch (B scenes, N padded agents, T_h history and T_f future steps)::

    history [B, N, T_h, 4] --FeatureExtractor--> nodes [B, N, T_h, 64], |e_ij|^2 [B*T_h, N, N]
        --GDATEncoder (K rounds per step, temporal attention)--> v_h [B, N, D]
    future (training only) --same FeatureExtractor, its own GDATEncoder--> v_f [B, N, D]
    q(z | x, y) = N(f_enc([v_h || v_f])),  p(z | y) = N(0, I), N(f_prior(v_h)) or a mixture sum_c pi_c N_c(v_h)
    z --GRU([v_h || z]) -> saturation -> bicycle cell (or displacements)--> poses in each agent's t0 frame
        --rotate by the t0 heading, shift by the t0 position--> [B, N, K, T_f, 3] world poses

Everything after the graphs runs on the M real agents only (gathered with ``agent_mask``); padding agents
never reach a loss and come out as zeros.

Deviations from the paper (documented in ``wagdat.config``): a residual connection + LayerNorm around each
GDAT round, a history-conditioned prior and the best-of-K variety loss in the shipped default (the ``paper``
preset turns both off), the constant-velocity residual of the displacement decoder, the initial steering angle
of the bicycle estimated from the last observed yaw rate.
"""

from __future__ import annotations

import copy
import logging
import math
from typing import Any, NamedTuple

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from wagdat import metrics
from wagdat.config import SAMPLE_SELECTS, ModelConfig, SampleNoise, SampleOrder, SampleSelect
from wagdat.data.batch import SceneBatch
from wagdat.dynamics import (
    STEER_MIN_SPEED,
    BicycleState,
    initial_steering,
    steering_bound,
    wrap_angle,
    yaw_rate,
)
from wagdat.layout import HEADING, POSE_DIM, SPEED, XY
from wagdat.nn.cvae import GaussianHead, MixtureHead, kl_diag_gaussians, mmd, reparameterize
from wagdat.nn.decoder import BicycleDecoder, DisplacementDecoder
from wagdat.nn.features import FeatureExtractor, mlp, rotate
from wagdat.nn.gdat import GDATEncoder
from wagdat.predictor import PredictorInfo, Randomness, SampleMode, scene_generators, scene_normals, torch_normals
from wagdat.qmc import sobol_normals, with_lattice_axes, with_quantile_axis
from wagdat.registry import register_model
from wagdat.selection import candidate_count, order_by_progress, select_representatives

logger = logging.getLogger(__name__)

DEFAULT_PATCH_SIZE = 16


def _fit_history(tensor: Tensor | None, mask: Tensor | None, steps: int) -> tuple[Tensor | None, Tensor | None]:
    """Cut (keep the last ``steps``) or front-pad with masked zeros the time axis (dim 2) to ``steps``."""
    if tensor is None:
        return None, mask
    t = tensor.shape[2]
    if t > steps:
        return tensor[:, :, t - steps :], None if mask is None else mask[:, :, t - steps :]
    if t < steps:
        pad = tensor.new_zeros(*tensor.shape[:2], steps - t, *tensor.shape[3:])
        new_mask = None
        if mask is not None:
            new_mask = torch.cat([mask.new_zeros(*mask.shape[:2], steps - t), mask], dim=2)
        return torch.cat([pad, tensor], dim=2), new_mask
    return tensor, mask


def _weighted_poses(poses: Tensor, weights: Tensor) -> Tensor:
    """``poses [M, C, T, 3]`` averaged over C with ``weights [M, C]`` (summing to 1): x, y linearly, the heading
    as the direction of the weighted sum of unit vectors. Returns [M, 1, T, 3]."""
    w = weights[:, :, None]  # [M, C, 1]
    xy = (w[..., None] * poses[..., :2]).sum(1)  # [M, T, 2]
    psi = torch.atan2((w * torch.sin(poses[..., 2])).sum(1), (w * torch.cos(poses[..., 2])).sum(1))  # [M, T]
    return torch.cat([xy, psi[..., None]], dim=-1)[:, None]


_KINEMATIC_FEATURES = 5  # per history step, decoder.kinematic_skip: x, y, heading, speed (t0 frame) and the mask
# per history step, decoder.initial_steer_hidden: the heading difference to the step before (none at the first), the
# speed and the mask; plus the estimated steering angle once
_STEER_FEATURES_PER_STEP = 3


class InitialState(NamedTuple):
    """``SocialWaGDAT.initial_state``: where each real agent's decode starts, ``[M]`` each (agent_mask order)."""

    v_h: Tensor  # [M, D]: the history encodings
    speed: Tensor  # m/s
    estimate: Tensor  # rad: the steering angle from the history (refined by decoder.initial_steer_hidden's MLP)
    delta: Tensor  # rad: the steering angle the rollout starts from (the estimate plus the decoder's offset)
    l_f: Tensor  # m
    l_r: Tensor  # m


class _HistoryInputs(NamedTuple):
    """``SocialWaGDAT._history_inputs``: the history fitted to ``info.history_steps``, zeros where masked."""

    history: Tensor  # [B, N, T_h, 4]
    mask: Tensor  # [B, N, T_h] bool, padding agents masked
    origin: Tensor  # [B, N, 2]: each agent's t0 position (0 for padding)
    yaw: Tensor  # [B, N]: its t0 heading
    patches: Tensor | None  # the context patches fitted to the same steps, if the batch has them


@register_model("wagdat")
class SocialWaGDAT(nn.Module):
    """Social-WaGDAT, a ``Predictor`` and ``TrainableModel`` (see ``wagdat.predictor``, ``wagdat.registry``).

    Args:
        config: the model configuration.
        dt: seconds per step.
        history_steps: T_h the model reads (longer histories are cut, shorter ones front-padded and masked).
        horizon_steps: the longest T_f it predicts.
        kind: ``"vehicle"`` or ``"pedestrian"``.
        patch_size: P, the side of the context patches in cells.
        context_maps: serialised context maps (``ContextMap.to_state()`` by network), stored for the service.
        patch_spec: the data side's patch specification as a plain dict, stored for the service.

    Attributes:
        info: the ``PredictorInfo``.
        context_maps_state: ``context_maps`` as given (returned by ``extra_state``).
        attention_weights: the last forward pass's attention (detached): ``{"history": {"topological":
            [per round [B, T_h, H, N, N]], "temporal": [B, N, H_t, T_h]}, "future": ...}``.
    """

    def __init__(
        self,
        config: ModelConfig,
        *,
        dt: float,
        history_steps: int,
        horizon_steps: int,
        kind: str = "vehicle",
        patch_size: int = DEFAULT_PATCH_SIZE,
        context_maps: dict[str, Any] | None = None,
        patch_spec: dict[str, Any] | None = None,
    ) -> None:
        super().__init__()
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be positive, got {dt}")
        if history_steps < 1 or horizon_steps < 1:
            raise ValueError(f"history_steps and horizon_steps must be >= 1, got {history_steps}, {horizon_steps}")
        if kind not in ("vehicle", "pedestrian"):
            raise ValueError(f"kind must be 'vehicle' or 'pedestrian', got {kind!r}")
        self.config = config
        self.dt, self.patch_size = float(dt), int(patch_size)
        self.context_maps_state: dict[str, Any] = dict(context_maps or {})
        self.patch_spec = dict(patch_spec) if patch_spec else None
        self.info = PredictorInfo(
            name="wagdat",
            kind=kind,
            dt=float(dt),
            history_steps=int(history_steps),
            horizon_steps=int(horizon_steps),
            uses_context=config.uses_context,
        )
        f, g, lat, dec = config.features, config.graph, config.latent, config.decoder
        slope = g.negative_slope
        self.features = FeatureExtractor(
            f, g.node_dim, g.edge_threshold_m, config.uses_context, patch_size, slope, use_edges=config.uses_attention
        )

        def encoder() -> GDATEncoder:
            return GDATEncoder(
                g.node_dim,
                g.gdat_heads,
                g.gdat_rounds,
                g.gdat_residual,
                g.temporal_heads,
                g.temporal_merge,
                config.uses_attention,
                slope,
            )

        self.history_encoder = encoder()
        self.future_encoder = encoder()
        d_h, d_f = self.history_encoder.out_dim, self.future_encoder.out_dim
        self.posterior = GaussianHead(d_h + d_f, lat.latent_dim, lat.encoder_hidden, lat.encoder_layers, slope)
        self.prior: nn.Module | None = None
        if lat.prior == "history":
            self.prior = GaussianHead(d_h, lat.latent_dim, lat.encoder_hidden, lat.encoder_layers, slope)
        elif lat.prior == "modes":
            self.prior = MixtureHead(
                d_h, lat.latent_dim, lat.prior_modes, lat.encoder_hidden, lat.encoder_layers, slope
            )
        # latent.point_head: weights over the modes and constant velocity for the single sample (reads v_h detached).
        self.point_head = (
            mlp(d_h, lat.encoder_hidden, lat.prior_modes + 1, lat.encoder_layers, slope) if lat.point_head else None
        )
        if config.decoder_kind == "bicycle":
            self.decoder: BicycleDecoder | DisplacementDecoder = BicycleDecoder(
                d_h + lat.latent_dim,
                dec.hidden,
                dec.input_every_step,
                dec.max_accel_mps2,
                dec.max_decel_mps2,
                dec.max_steer_rate_rps,
                dec.max_steer_rad,
                dec.substeps,
                dec.max_lateral_accel_mps2 or None,
                dec.steer_rate_bound == "lateral_jerk",
                dec.max_yaw_rate_rps or None,
                dec.initial_steer_offset_rad,
                d_h,
                first_step_steer_rate_scale=dec.first_step_steer_rate_scale,
                early_control_steps=dec.early_control_steps,
            )
        else:
            self.decoder = DisplacementDecoder(
                d_h + lat.latent_dim,
                dec.hidden,
                dec.input_every_step,
                f.position_scale_m,
                dec.displacement_cv_residual,
                dec.heading_min_step_m,
            )
        # decoder.kinematic_skip: the agent's own history, added to the encoding the main decoder reads (zero at
        # first). Built after the decoder, so the parts above draw the same initial weights with or without it.
        self.kinematic_skip: nn.Linear | None = None
        if dec.kinematic_skip:
            self.kinematic_skip = nn.Linear(_KINEMATIC_FEATURES * history_steps, d_h)
            nn.init.zeros_(self.kinematic_skip.weight)
            nn.init.zeros_(self.kinematic_skip.bias)
        # latent.point_latent: the single sample's offset from the prior's mean (reads v_h detached). Built last,
        # so the other parts draw the same initial weights with or without it.
        self.point_latent: nn.Module | None = None
        if lat.point_latent:
            self.point_latent = mlp(d_h, lat.encoder_hidden, lat.latent_dim, lat.encoder_layers, slope)
            last = [m for m in self.point_latent.modules() if isinstance(m, nn.Linear)][-1]
            nn.init.zeros_(last.weight)
            nn.init.zeros_(last.bias)
        # latent.point_decoder: the single sample's own decoder, a copy (no new random draws: the parts above keep
        # their initial weights with or without it).
        self.point_decoder: nn.Module | None = copy.deepcopy(self.decoder) if lat.point_decoder else None
        # latent.point_encoder: the single sample's own copy of the history encoder's graph attention.
        self.point_encoder: GDATEncoder | None = copy.deepcopy(self.history_encoder) if lat.point_encoder else None
        # decoder.nomap_decoder: the K samples' decoder for scenes without a context map, a copy (no random draws).
        self.nomap_decoder: nn.Module | None = copy.deepcopy(self.decoder) if dec.nomap_decoder else None
        # decoder.initial_steer_hidden: an MLP refining the estimated steering at t0 (zero at first). Built last,
        # so the other parts draw the same initial weights with or without it.
        self.initial_steer_mlp: nn.Sequential | None = None
        if dec.initial_steer_hidden > 0 and isinstance(self.decoder, BicycleDecoder):
            in_dim = d_h + _STEER_FEATURES_PER_STEP * history_steps
            self.initial_steer_mlp = mlp(in_dim, dec.initial_steer_hidden, 1, 3, slope)
            head = self.initial_steer_mlp[-1]
            assert isinstance(head, nn.Linear)
            nn.init.zeros_(head.weight)
            nn.init.zeros_(head.bias)

    # ------------------------------------------------------------------ TrainableModel
    def warm_start_copies(self, loaded: set[str]) -> list[str]:
        """After a warm start that set the state-dict keys ``loaded`` (loaded, or kept fresh on purpose): a
        ``point_decoder`` / ``nomap_decoder`` / ``point_encoder`` the checkpoint lacked starts as a copy of the
        loaded main decoder / history encoder. Returns the keys so filled."""
        filled = []
        for name, copy_of, source in (
            ("point_decoder", self.point_decoder, self.decoder),
            ("nomap_decoder", self.nomap_decoder, self.decoder),
            ("point_encoder", self.point_encoder, self.history_encoder),
        ):
            if copy_of is None or any(k.startswith(f"{name}.") for k in loaded):
                continue
            copy_of.load_state_dict(source.state_dict())
            filled += [f"{name}.{k}" for k in copy_of.state_dict()]
        return filled

    @classmethod
    def from_config(cls, config: dict[str, Any], extra: dict[str, Any]) -> SocialWaGDAT:
        """Build from the ``[model]`` config section and the data's facts.

        Args:
            config: see ``ModelConfig.from_dict`` (``preset``, ``variant``, section tables; ``name`` ignored).
            extra: ``dt``, ``history_steps``, ``horizon_steps`` (required); ``kind`` (default ``"vehicle"``),
                ``patch_size`` or ``patch_spec`` (a dict with ``size``), ``context_maps`` (optional).
        """
        missing = [k for k in ("dt", "history_steps", "horizon_steps") if k not in extra]
        if missing:
            raise KeyError(f"SocialWaGDAT.from_config: extra lacks {', '.join(missing)}")
        kind = str(extra.get("kind", "vehicle"))
        model_config = ModelConfig.from_dict(
            config, default_preset="pedestrians" if kind == "pedestrian" else "vehicles"
        )
        patch_spec = extra.get("patch_spec")
        patch_size = extra.get("patch_size")
        if patch_size is None:
            patch_size = int(patch_spec["size"]) if isinstance(patch_spec, dict) and "size" in patch_spec else 16
        return cls(
            model_config,
            dt=float(extra["dt"]),
            history_steps=int(extra["history_steps"]),
            horizon_steps=int(extra["horizon_steps"]),
            kind=kind,
            patch_size=int(patch_size),
            context_maps=extra.get("context_maps"),
            patch_spec=patch_spec if isinstance(patch_spec, dict) else None,
        )

    def config_dict(self) -> dict[str, Any]:
        """The resolved ``ModelConfig`` as a dict (``ModelConfig.from_dict`` reads it back unchanged)."""
        return self.config.to_dict()

    def extra_state(self) -> dict[str, Any]:
        """What ``from_config`` needs beyond the config: dt, steps, kind, patch size, patch spec, context maps."""
        out: dict[str, Any] = {
            "dt": self.info.dt,
            "history_steps": self.info.history_steps,
            "horizon_steps": self.info.horizon_steps,
            "kind": self.info.kind,
            "patch_size": self.patch_size,
            "context_maps": self.context_maps_state,
        }
        if self.patch_spec is not None:
            out["patch_spec"] = self.patch_spec
        return out

    @property
    def attention_weights(self) -> dict[str, dict[str, Any]]:
        return {"history": self.history_encoder.last_attention, "future": self.future_encoder.last_attention}

    # ------------------------------------------------------------------ encoding
    def _history_inputs(self, batch: SceneBatch) -> _HistoryInputs:
        """Sanitised history tensors fitted to ``info.history_steps`` and each agent's t0 pose."""
        steps = self.info.history_steps
        history, hmask = _fit_history(batch.history, batch.history_mask, steps)
        patches, _ = _fit_history(batch.context_history, None, steps)
        assert history is not None and hmask is not None
        agent = batch.agent_mask.bool()
        mask = hmask.bool() & agent[..., None]  # [B, N, T_h]
        history = torch.where(mask[..., None], history, torch.zeros_like(history))  # garbage in padding -> 0
        origin = torch.where(agent[..., None], history[:, :, -1, XY], torch.zeros_like(history[:, :, -1, XY]))
        yaw = torch.where(agent, history[:, :, -1, HEADING], torch.zeros_like(history[:, :, -1, HEADING]))
        return _HistoryInputs(history, mask, origin, yaw, patches)

    def _context_valid(self, batch: SceneBatch, patches: Tensor | None) -> Tensor | None:
        if patches is None or not self.config.uses_context:
            return None
        if batch.context_valid is None:
            return torch.ones(batch.batch_size, dtype=torch.bool, device=patches.device)
        return batch.context_valid.bool()

    def _encode_history(
        self,
        inputs: _HistoryInputs,
        context_valid: Tensor | None,
        main_grad: bool = True,
        point: bool = True,
    ) -> tuple[Tensor, Tensor | None]:
        """The history encodings ``[B, N, D]``: the main one (under ``no_grad`` unless ``main_grad``) and, with
        ``point``, the single sample's (``latent.point_encoder``'s over the same features detached; else the main
        one detached; ``None`` without ``point``, so that K samples never run the point encoder)."""
        states, mask, origin, yaw, patches = inputs
        with torch.set_grad_enabled(main_grad and torch.is_grad_enabled()):
            nodes, edge_sq, adjacency = self._graph(states, mask, origin, yaw, patches, context_valid)
            v_h = self.history_encoder(nodes, mask, edge_sq, adjacency)
        if not point:
            return v_h, None
        if self.point_encoder is None:
            return v_h, v_h.detach()
        return v_h, self.point_encoder(nodes.detach(), mask, edge_sq.detach(), adjacency)

    def _graph(
        self,
        states: Tensor,
        mask: Tensor,
        origin: Tensor,
        yaw: Tensor,
        patches: Tensor | None,
        context_valid: Tensor | None,
    ) -> tuple[Tensor, Tensor, Tensor]:
        """A graph encoder's inputs from ``states [B, N, T, 4]`` (zeros where masked), ``mask [B, N, T]``: the node
        features, the squared edge features and the adjacency."""
        nodes = self.features.nodes(
            states, mask, origin, yaw, patches if self.config.uses_context else None, context_valid
        )
        edge_sq, adjacency = self.features.edges(states, mask)
        return nodes, edge_sq, adjacency

    # ------------------------------------------------------------------ decoding
    def _decode(
        self,
        v_h: Tensor,
        z: Tensor,
        speed0: Tensor,
        delta0: Tensor,
        axles: tuple[Tensor, Tensor],
        steps: int,
        decoder: nn.Module | None = None,
        no_map: Tensor | None = None,
    ) -> Tensor:
        """Decode in the agents' t0 frames.

        Args:
            v_h: [M, D] history encodings; z: [M, K, Z]; speed0, delta0: [M]; axles: (l_f, l_r), [M] each.
            steps: T_f.
            decoder: the module to decode with (default ``self.decoder``; the single sample's ``point_decoder``).
            no_map: [M] (``_no_map``): with the default decoder, these agents (scenes without a context map)
                decode with ``decoder.nomap_decoder`` instead.

        Returns:
            [M, K, T_f, 3] poses in each agent's t0 frame.
        """
        if decoder is None and no_map is not None and bool(no_map.any()):
            if bool(no_map.all()):
                return self._decode(v_h, z, speed0, delta0, axles, steps, self.nomap_decoder)
            out = z.new_empty(z.shape[0], z.shape[1], steps, POSE_DIM)
            for rows, part in ((~no_map, self.decoder), (no_map, self.nomap_decoder)):
                ax = (axles[0][rows], axles[1][rows])
                out[rows] = self._decode(v_h[rows], z[rows], speed0[rows], delta0[rows], ax, steps, part)
            return out
        m, k, _ = z.shape
        x = torch.cat([v_h[:, None].expand(-1, k, -1), z], dim=-1).reshape(m * k, -1)  # [M*K, D+Z]
        rep = lambda t: t[:, None].expand(-1, k).reshape(m * k)  # noqa: E731 - [M] -> [M*K]
        decoder = self.decoder if decoder is None else decoder
        with torch.profiler.record_function("decoder"):
            if isinstance(decoder, BicycleDecoder):
                zeros = speed0.new_zeros(m * k)
                initial = BicycleState(x=zeros, y=zeros, psi=zeros, v=rep(speed0), delta=rep(delta0))
                poses, _, _ = decoder(x, initial, rep(axles[0]), rep(axles[1]), steps, self.dt)
            else:
                poses = decoder(x, rep(speed0), steps, self.dt)
        return poses.view(m, k, steps, POSE_DIM)

    def _no_map(self, context_valid: Tensor | None, agent: Tensor) -> Tensor | None:
        """``[M]``: which of the agents selected by ``agent`` [B, N] are in a scene without a context map
        (``context_valid`` False, or no patches at all: ``None``); ``None`` for a model without
        ``decoder.nomap_decoder``, whose samples all come from the main decoder."""
        if self.nomap_decoder is None:
            return None
        if context_valid is None:
            return agent.new_ones(int(agent.sum()))
        return (~context_valid.bool())[:, None].expand_as(agent)[agent]

    def _decoder_input(self, v_h: Tensor, inputs: _HistoryInputs, agent: Tensor) -> Tensor:
        """The history encodings ``[M, D]`` the main decoder reads: ``v_h`` plus, with ``decoder.kinematic_skip``,
        the linear map of the agents' own histories in their t0 frames (see ``DecoderConfig``)."""
        if self.kinematic_skip is None:
            return v_h
        hist, mask = inputs.history[agent], inputs.mask[agent].to(v_h.dtype)  # [M, T_h, 4], [M, T_h]
        origin, yaw = inputs.origin[agent], inputs.yaw[agent]
        local = rotate(hist[..., XY] - origin[:, None], -yaw[:, None]) / 10.0  # [M, T_h, 2]
        heading = wrap_angle(hist[..., HEADING] - yaw[:, None])
        feats = torch.cat([local, heading[..., None], hist[..., SPEED, None] / 10.0], dim=-1) * mask[..., None]
        feats = torch.cat([feats, mask[..., None]], dim=-1)  # [M, T_h, 5]
        return v_h + self.kinematic_skip(feats.flatten(1))

    def _point_decoder_input(self, v_p: Tensor, inputs: _HistoryInputs, agent: Tensor) -> Tensor:
        """What the single sample decodes from: ``latent.point_decoder`` reads ``v_p [M, D]`` as it is; without
        it the single sample goes through the main decoder, which reads ``_decoder_input``."""
        return v_p if self.point_decoder is not None else self._decoder_input(v_p, inputs, agent)

    def _agent_dynamics(
        self, batch: SceneBatch, inputs: _HistoryInputs, agent: Tensor, v_h: Tensor
    ) -> tuple[Tensor, Tensor, tuple[Tensor, Tensor]]:
        """``speed0, delta0, (l_f, l_r)`` of the M agents selected by ``agent`` ([M] each; see
        ``DecoderConfig.reference_point``); ``v_h`` [M, D]: their history encodings, which
        ``decoder.initial_steer_hidden``'s MLP reads."""
        history, mask = inputs.history, inputs.mask
        dec = self.config.decoder
        speed0 = history[:, :, -1, SPEED][agent].clamp_min(0.0)
        length = batch.length[agent].to(speed0.dtype)
        known = torch.isfinite(length) & (length > 0)
        half = torch.where(known, dec.axle_length_fraction * torch.nan_to_num(length, nan=0.0), dec.default_rear_axle_m)
        half = half.clamp_min(0.1)  # half the wheelbase
        if dec.reference_point == "rear_axle":
            l_f, l_r = 2.0 * half, torch.zeros_like(half)
        else:
            l_f, l_r = half, half
        if history.shape[2] >= 2 and isinstance(self.decoder, BicycleDecoder):
            yaw_rate = wrap_angle(history[:, :, -1, HEADING] - history[:, :, -2, HEADING])[agent] / self.dt
            valid = (mask[:, :, -1] & mask[:, :, -2])[agent]
            delta0 = initial_steering(yaw_rate, speed0, l_f, l_r, dec.max_steer_rad, valid)
            if self.initial_steer_mlp is not None:
                delta0 = self._refined_steering(inputs, agent, v_h, speed0, delta0, l_f + l_r)
        else:
            delta0 = torch.zeros_like(speed0)
        return speed0, delta0, (l_f, l_r)

    def _refined_steering(
        self, inputs: _HistoryInputs, agent: Tensor, v_h: Tensor, speed0: Tensor, delta0: Tensor, wheelbase: Tensor
    ) -> Tensor:
        """``decoder.initial_steer_hidden``: the estimate ``delta0`` [M] moved by the MLP by up to twice the speed's
        steering bound, so it can reach any angle within the bound (unchanged below the estimate's speed limit)."""
        assert self.initial_steer_mlp is not None
        dec = self.config.decoder
        hist, mask = inputs.history[agent], inputs.mask[agent]  # [M, T_h, 4], [M, T_h]
        both = mask[:, 1:] & mask[:, :-1]
        turn = wrap_angle(hist[:, 1:, HEADING] - hist[:, :-1, HEADING]) * both  # [M, T_h - 1]
        maskf = mask.to(v_h.dtype)
        speed = hist[..., SPEED] / 10.0 * maskf
        feats = torch.cat([v_h.detach(), turn * 10.0, speed, maskf, delta0[:, None] * 10.0], dim=-1)
        bound = steering_bound(
            speed0, wheelbase, dec.max_steer_rad, dec.max_lateral_accel_mps2 or None, dec.max_yaw_rate_rps or None
        )
        moved = delta0 + 2.0 * bound * torch.tanh(self.initial_steer_mlp(feats)[:, 0])
        # A decoder with decoder.initial_steer_offset_rad clips after its own offset, and a warm start must hand it
        # the estimate unchanged; without one, the refined angle is clipped here.
        assert isinstance(self.decoder, BicycleDecoder)
        if self.decoder.initial_steer is None:
            moved = torch.maximum(torch.minimum(moved, bound), -bound)
        return torch.where(speed0 > STEER_MIN_SPEED, moved, delta0)

    def initial_state(self, batch: SceneBatch) -> InitialState:
        """The decoder's starting point for every real agent of ``batch`` (no gradients; for the benchmarks that
        look at the first step): the samples' decoder's, or ``decoder.nomap_decoder``'s for the agents of scenes
        without a context map. With the displacement decoder the steering angles are 0."""
        with torch.inference_mode():
            inputs, agent = self._history_inputs(batch), batch.agent_mask.bool()
            context_valid = self._context_valid(batch, inputs.patches)
            v_h = self._encode_history(inputs, context_valid, False)[0][agent]
            speed0, delta0, (l_f, l_r) = self._agent_dynamics(batch, inputs, agent, v_h)
            delta = delta0
            if isinstance(self.decoder, BicycleDecoder):
                x = self._decoder_input(v_h, inputs, agent)
                delta = self.decoder.initial_delta(x, speed0, delta0, l_f, l_r)
                no_map = self._no_map(context_valid, agent)
                if isinstance(self.nomap_decoder, BicycleDecoder) and no_map is not None and bool(no_map.any()):
                    own = self.nomap_decoder.initial_delta(x, speed0, delta0, l_f, l_r)
                    delta = torch.where(no_map, own, delta)
            return InitialState(v_h, speed0, delta0, delta, l_f, l_r)

    def _prior(self, v_h: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """The prior's components: means and log-variances ``[M, C, Z]``, mode logits ``[M, C]`` (C = 1 but for
        ``latent.prior = "modes"``)."""
        if isinstance(self.prior, MixtureHead):
            return self.prior(v_h)
        if self.prior is None:
            zeros = v_h.new_zeros(v_h.shape[0], 1, self.config.latent.latent_dim)
            return zeros, zeros, zeros[..., 0]
        mean, logvar = self.prior(v_h)
        return mean[:, None], logvar[:, None], mean.new_zeros(mean.shape[0], 1)

    # ------------------------------------------------------------------ Predictor
    def predict(
        self,
        batch: SceneBatch,
        num_samples: int,
        *,
        horizon_steps: int | None = None,
        generator: Randomness = None,
        mode: SampleMode = "sample",
        sample_select: SampleSelect | None = None,
    ) -> Tensor:
        """Predict ``num_samples`` futures per agent (see ``wagdat.predictor.Predictor.predict``).

        Args:
            sample_select: overrides ``latent.sample_select`` for this call (``None``: the checkpoint's setting;
                ``"kmeans"`` or ``"kmedoids"`` on an i.i.d. model uses its ``latent.sample_candidates``). The
                service's per-request ``sample_select`` lands here.

        Returns:
            [B, N, K, T_f, 3] world poses (x, y, heading); padding agents hold zeros.
        """
        steps = self.info.horizon_steps if horizon_steps is None else int(horizon_steps)
        if not 1 <= steps <= self.info.horizon_steps:
            raise ValueError(f"horizon_steps must be in 1..{self.info.horizon_steps}, got {steps}")
        if num_samples < 1:
            raise ValueError(f"num_samples must be >= 1, got {num_samples}")
        if mode not in ("sample", "mean"):
            raise ValueError(f"mode must be 'sample' or 'mean', got {mode!r}")
        if sample_select is not None and sample_select not in SAMPLE_SELECTS:
            raise ValueError(f"sample_select must be one of {', '.join(SAMPLE_SELECTS)} or None, got {sample_select!r}")
        with torch.inference_mode():
            b, n = batch.agent_mask.shape
            inputs = self._history_inputs(batch)
            agent = batch.agent_mask.bool()
            out = batch.history.new_zeros(b, n, num_samples, steps, POSE_DIM)
            if not bool(agent.any()):
                return out
            ctx_valid = self._context_valid(batch, inputs.patches)
            v_h_all, v_p_all = self._encode_history(inputs, ctx_valid, point=mode == "mean")
            v_h = v_h_all[agent]  # [M, D]
            means, logvars, logits = self._prior(v_h)
            m, c, zdim = means.shape
            speed0, delta0, axles = self._agent_dynamics(batch, inputs, agent, v_h)
            origin, yaw = inputs.origin[agent], inputs.yaw[agent]  # [M, 2], [M]
            if mode == "mean" and self.point_head is not None:
                v_dec = self._decoder_input(v_h, inputs, agent)
                local = self._point_prediction(v_h, v_dec, means, speed0, delta0, axles, steps)
                local = local.expand(-1, num_samples, -1, -1)
                return self._to_world(out, agent, local, origin, yaw)
            order = torch.argsort(logits, dim=-1, descending=True, stable=True)  # [M, C]: modes by weight
            if mode == "mean":  # the likeliest mode's mean (plus the point latent), one deterministic decode through
                # latent.point_decoder where there is one, the same for every sample
                assert v_p_all is not None
                v_p = v_p_all[agent]  # latent.point_encoder's, where there is one
                if self.point_latent is not None:
                    z = self._point_latent_sample(v_p, means, logits)  # [M, 1, Z]
                else:
                    z = means.gather(1, order[:, :1, None].expand(m, 1, zdim))
                v_in = self._point_decoder_input(v_p, inputs, agent)
                local = self._decode(v_in, z, speed0, delta0, axles, steps, self.point_decoder)
                return self._to_world(out, agent, local.expand(-1, num_samples, -1, -1), origin, yaw)
            # latent.sample_select = "kmeans" or "kmedoids": draw S candidates, keep K representatives (below).
            draws = self.candidate_count(num_samples, sample_select)
            # Sample s draws from the s-th most likely mode (cycling when S > C). With one component this is plain
            # sampling from the Gaussian prior.
            comp = order[:, torch.arange(draws, device=means.device) % c]  # [M, S]
            index = comp[..., None].expand(m, draws, zdim)
            mean, logvar = means.gather(1, index), logvars.gather(1, index)  # [M, S, Z]
            per_scene = scene_generators(generator, b)
            sobol = self.config.latent.sample_noise in ("sobol", "quantile", "lattice")
            single = generator if isinstance(generator, torch.Generator) else None  # when per_scene is None
            if per_scene is None and not sobol:
                noise = torch.randn(m, draws, zdim, generator=single, dtype=mean.dtype).to(mean.device)
            elif per_scene is None:  # generators live on the CPU (wagdat.predictor.Randomness)
                noise = sobol_normals((m, draws, zdim), single, mean.dtype).to(mean.device)
            else:  # [M, S, Z]: the agents are scene-major, as agent_mask orders them
                draw = sobol_normals if sobol else torch_normals
                scene_draws = scene_normals(per_scene, agent, lambda c: (c, draws, zdim), mean.dtype, draw)
                noise = torch.cat(scene_draws).to(mean.device)
            if self.config.latent.sample_noise == "quantile":
                noise = with_quantile_axis(noise, self._principal_latent_axis(logvar))
            elif self.config.latent.sample_noise == "lattice":
                noise = with_lattice_axes(noise, self._latent_axes(logvar, 2))
            z = reparameterize(mean, logvar, noise)
            v_dec = self._decoder_input(v_h, inputs, agent)
            no_map = self._no_map(ctx_valid, agent)
            local = self._decode(v_dec, z, speed0, delta0, axles, steps, no_map=no_map)  # [M, S, T, 3]
            if draws > num_samples:
                with torch.profiler.record_function("select"):
                    method = sample_select or self.config.latent.sample_select
                    local = select_representatives(local, num_samples, method)  # [M, K, T, 3]
            if self.config.latent.sample_order == "progress":
                local = order_by_progress(local)
            return self._to_world(out, agent, local, origin, yaw)

    def _principal_latent_axis(self, logvar: Tensor) -> Tensor:
        """Each agent's latent axis that moves its decoded samples most, ``[M]`` from the draws' ``logvar [M, S, Z]``
        (one Gaussian's, the same for every draw: ``latent.sample_noise = "quantile"`` excludes the mixture prior):
        the largest of the decoder's input weights on that axis (the column norm) times the prior's standard
        deviation along it (the quantile noise puts its design there)."""
        return self._latent_axes(logvar, 1)[:, 0]

    def _latent_axes(self, logvar: Tensor, count: int) -> Tensor:
        """Each agent's ``count`` latent axes that move its decoded samples most, most first, ``[M, count]``, by
        ``_principal_latent_axis``'s measure (the decoder's input weight norm on the axis times the prior's
        standard deviation along it)."""
        zdim = logvar.shape[-1]
        # [Z]: the GRU's input weights on z, which enters at its first step
        weights = self.decoder.core.gru.get_parameter("weight_ih_l0")[:, -zdim:].norm(dim=0)
        score = weights * (0.5 * logvar[:, 0]).exp()  # [M, Z]
        axes = []
        for _ in range(count):  # argmax after argmax: the first is exactly _principal_latent_axis's
            axes.append(score.argmax(dim=-1))
            score = score.scatter(1, axes[-1][:, None], -math.inf)
        return torch.stack(axes, dim=1)

    @property
    def sample_select(self) -> SampleSelect:
        """``latent.sample_select``: how ``predict`` picks its samples unless told otherwise (the service lists it)."""
        return self.config.latent.sample_select

    @property
    def sample_noise(self) -> SampleNoise:
        """``latent.sample_noise``: independent ("random"), quasi-random ("sobol") or quasi-random with a fixed design
        along each agent's principal latent axis ("quantile") or its two most sensitive ones ("lattice") prior
        noise."""
        return self.config.latent.sample_noise

    @property
    def sample_order(self) -> SampleOrder:
        """``latent.sample_order``: whether a scene's k-th samples pair the agents by rank of progress."""
        return self.config.latent.sample_order

    def candidate_count(self, num_samples: int, sample_select: SampleSelect | None = None) -> int:
        """The prior draws behind ``num_samples`` samples: ``num_samples`` for i.i.d. draws,
        ``ceil(latent.sample_candidates * num_samples)`` for K-means or K-medoids selection (``sample_select``, default
        ``latent.sample_select``)."""
        latent = self.config.latent
        if (sample_select or latent.sample_select) == "iid":
            return num_samples
        return candidate_count(num_samples, latent.sample_candidates)

    @staticmethod
    def _to_world(out: Tensor, agent: Tensor, local: Tensor, origin: Tensor, yaw: Tensor) -> Tensor:
        """Write ``local`` poses [M, K, T, 3] (each agent's t0 frame) into ``out[agent]`` as world poses."""
        xy = rotate(local[..., :2], yaw[:, None, None]) + origin[:, None, None]
        psi = wrap_angle(local[..., 2] + yaw[:, None, None])
        out[agent] = torch.cat([xy, psi[..., None]], dim=-1)
        return out

    def _point_prediction(
        self,
        v_h: Tensor,
        v_dec: Tensor,
        means: Tensor,
        speed0: Tensor,
        delta0: Tensor,
        axles: tuple[Tensor, Tensor],
        steps: int,
    ) -> Tensor:
        """``latent.point_head``'s single trajectory [M, 1, T, 3]: the modes' mean trajectories (decoded from
        ``v_dec``, ``_decoder_input``) and the constant-velocity one averaged with the head's weights (read from
        ``v_h``; positions linearly, headings on the circle)."""
        assert self.point_head is not None
        modes = self._decode(v_dec, means, speed0, delta0, axles, steps)  # [M, C, T, 3]
        candidates = torch.cat([modes, self._constant_velocity(speed0, steps)], dim=1)  # [M, C + 1, T, 3]
        return _weighted_poses(candidates, F.softmax(self.point_head(v_h), dim=-1))

    def _constant_velocity(self, speed0: Tensor, steps: int) -> Tensor:
        """Straight on at the t0 speed, in each agent's t0 frame: [M, 1, T, 3] (the point head's last candidate)."""
        t = torch.arange(1, steps + 1, dtype=speed0.dtype, device=speed0.device) * self.dt  # [T]
        x = speed0[:, None] * t  # [M, T]
        return torch.stack([x, torch.zeros_like(x), torch.zeros_like(x)], dim=-1)[:, None]

    # ------------------------------------------------------------------ training
    def training_loss(self, batch: SceneBatch) -> dict[str, Tensor]:
        """Loss terms on a batch with ground truth.

        ``loss = gamma * l2 + alpha * kl + beta * mmd + variety_weight * variety + mode_weight * mode_ce
        + point_weight * point + initial_steer_weight * steer`` where
        ``l2`` is the mean squared position error (m^2) of the posterior sample over valid future steps, ``kl``
        the mean KL(q || p) per agent (nats; for the mixture prior its upper bound ``KL(q || p_c) - log pi_c``
        with c the mode nearest the posterior or the variety term's winner, ``loss.mode_assignment``; with
        ``loss.kl_free_bits`` the floored sum over dimensions of their mean over the agents), ``mmd``
        between the batch's posterior and prior samples, ``variety`` the best-of-K_train error of prior samples
        (``loss.variety_distance``, the steps weighed by ``loss.variety_early_weight``, plus
        ``loss.variety_final_weight`` times the last step's; 0 when disabled),
        ``mode_ce`` the cross-entropy of the mode weights against the winning sample's mode (mixture prior only,
        else 0), ``point`` the ADE (m) of ``latent.point_head``'s average of the variety samples (its gradient
        reaches the head alone) or of ``latent.point_latent``'s single sample (else 0; added with
        ``loss.point_weight``), ``steer`` the initial steering's error (``loss.initial_steer_weight``, else 0).
        ``ade`` (metres, posterior sample) is for logging.

        Raises:
            ValueError: the batch has no ground truth.
        """
        if batch.future is None or batch.future_mask is None:
            raise ValueError("training_loss needs a batch with future and future_mask")
        cfg = self.config
        inputs = self._history_inputs(batch)
        agent = batch.agent_mask.bool()
        fmask = batch.future_mask.bool() & agent[..., None]  # [B, N, T_f]
        has_future = fmask.any(-1)  # [B, N]
        zero = batch.history.new_zeros(())
        if not bool(has_future.any()):
            keys = ("loss", "l2", "kl", "mmd", "variety", "mode_ce", "point", "steer", "ade")
            return dict.fromkeys(keys, zero)
        future = torch.where(fmask[..., None], batch.future, torch.zeros_like(batch.future))
        steps = future.shape[2]
        origin, yaw = inputs.origin, inputs.yaw
        ctx_valid = self._context_valid(batch, inputs.patches)
        v_h_all, v_p_all = self._encode_history(inputs, ctx_valid, point=self.point_latent is not None)  # [B, N, D]
        fut_ctx_valid = self._context_valid(batch, batch.context_future)
        f_nodes, f_edge_sq, f_adjacency = self._graph(future, fmask, origin, yaw, batch.context_future, fut_ctx_valid)
        v_f_all = self.future_encoder(f_nodes, fmask, f_edge_sq, f_adjacency)  # [B, N, D]

        sel = has_future  # the M agents that have something to reconstruct
        v_h, v_f = v_h_all[sel], v_f_all[sel]  # [M, D]
        with torch.profiler.record_function("cvae"):
            mean_q, logvar_q = self.posterior(torch.cat([v_h, v_f], dim=-1))  # [M, Z]
            means_p, logvars_p, logits_p = self._prior(v_h)  # [M, C, Z], [M, C, Z], [M, C]
            m, c, zdim = means_p.shape
            z_q = reparameterize(mean_q, logvar_q, torch.randn_like(mean_q))  # [M, Z]
            if c == 1:
                mean_p, logvar_p = means_p[:, 0], logvars_p[:, 0]
                if cfg.loss.kl_free_bits > 0:  # per dimension, averaged over the agents, floored
                    kl_d = kl_diag_gaussians(
                        mean_q[..., None], logvar_q[..., None], mean_p[..., None], logvar_p[..., None]
                    )
                    kl = kl_d.mean(0).clamp(min=cfg.loss.kl_free_bits).sum()
                else:
                    kl = kl_diag_gaussians(mean_q, logvar_q, mean_p, logvar_p).mean()
            else:
                # KL(q || sum_c pi_c p_c) <= min_c KL(q || p_c) - log pi_c: the mode nearest the posterior.
                log_pi = F.log_softmax(logits_p, dim=-1)
                kl_c = kl_diag_gaussians(mean_q[:, None], logvar_q[:, None], means_p, logvars_p) - log_pi  # [M, C]
                kl = kl_c.min(dim=-1).values.mean()  # loss.mode_assignment = "posterior"; "winner" below
                drawn = torch.multinomial(log_pi.detach().exp(), 1)[..., None].expand(m, 1, zdim)  # [M, 1, Z]
                mean_p, logvar_p = means_p.gather(1, drawn)[:, 0], logvars_p.gather(1, drawn)[:, 0]
            z_p = reparameterize(mean_p, logvar_p, torch.randn_like(mean_p))
            mmd_term = mmd(z_q, z_p, cfg.latent.mmd_kernel, cfg.latent.mmd_bandwidth)
        use_variety = cfg.loss.variety_weight > 0
        z = z_q[:, None]  # [M, 1, Z]
        if use_variety:
            k = cfg.loss.variety_samples
            comp = torch.arange(k, device=means_p.device) % c  # the modes in turn
            if cfg.loss.variety_noise in ("sobol", "quantile"):  # from torch's global generator, as randn is
                noise = sobol_normals((m, k, zdim), None, means_p.dtype).to(means_p.device)
            else:
                noise = torch.randn(m, k, zdim, dtype=means_p.dtype, device=means_p.device)
            logvars_k = logvars_p[:, comp]  # [M, K, Z]
            if cfg.loss.variety_noise == "quantile":  # the design inference's quantile noise puts on the same axis
                with torch.no_grad():
                    noise = with_quantile_axis(noise, self._principal_latent_axis(logvars_k))
            z = torch.cat([z, reparameterize(means_p[:, comp], logvars_k, noise)], dim=1)  # [M, 1+K, Z]

        z_point = None
        if self.point_latent is not None:
            assert v_p_all is not None
            z_point = self._point_latent_sample(v_p_all[sel], means_p.detach(), logits_p)  # [M, 1, Z]
            if self.point_decoder is None:
                z = torch.cat([z, z_point], dim=1)
        ph = batch.history.new_zeros(())  # placeholder so every key exists
        speed0, delta0, axles = self._agent_dynamics(batch, inputs, sel, v_h)
        v_dec = self._decoder_input(v_h, inputs, sel)
        no_map = self._no_map(ctx_valid, sel)
        local = self._decode(v_dec, z, speed0, delta0, axles, steps, no_map=no_map)  # [M, 1(+K)(+1), T_f, 3]
        if self.point_decoder is not None:  # its own decoder, fed its own history encoding: [M, 1, T_f, 3] appended
            assert z_point is not None and v_p_all is not None
            point_local = self._decode(v_p_all[sel], z_point, speed0, delta0, axles, steps, self.point_decoder)
            local = torch.cat([local, point_local], dim=1)
        target = self._local_target(future, origin, yaw, sel)  # [M, T_f, 2]
        m_f = fmask[sel].to(target.dtype)  # [M, T_f]
        sq = ((local[..., :2] - target[:, None]) ** 2).sum(-1)  # [M, 1(+K), T_f]
        valid_steps = m_f.sum()
        l2 = (sq[:, 0] * m_f).sum() / valid_steps
        ade = (torch.sqrt(sq[:, 0] + 1e-12) * m_f).sum() / valid_steps
        mode_ce = ph
        if self.point_latent is not None:
            point_sq, sq, local = sq[:, -1], sq[:, :-1], local[:, :-1]
        if use_variety:
            err = sq[:, 1:] if cfg.loss.variety_distance == "squared" else torch.sqrt(sq[:, 1:] + 1e-12)
            step_w = m_f
            if cfg.loss.variety_early_weight > 0:  # 1 + w at the first step, falling linearly to 1 at the last
                ramp = torch.linspace(1.0, 0.0, m_f.shape[-1], dtype=m_f.dtype, device=m_f.device)
                step_w = m_f * (1.0 + cfg.loss.variety_early_weight * ramp)
            if cfg.loss.variety_steps > 0:  # the first N steps only; an agent with none of them valid scores 0
                first = torch.arange(m_f.shape[-1], device=m_f.device) < cfg.loss.variety_steps
                step_w = step_w * first.to(step_w.dtype)
            weight = step_w.sum(-1, keepdim=True).clamp_min(1e-12)
            per_sample = (err * step_w[:, None]).sum(-1) / weight  # [M, K]
            if cfg.loss.variety_final_weight > 0:  # plus the error at each agent's last valid future step
                last = metrics.last_valid_step(fmask[sel])  # [M]
                final = err.gather(-1, last[:, None, None].expand(-1, err.shape[1], 1))[..., 0]  # [M, K]
                per_sample = per_sample + cfg.loss.variety_final_weight * final
            best, winner = per_sample.min(dim=1)
            variety = best.mean()
            if c > 1:
                mode_ce = F.cross_entropy(logits_p, comp[winner])
                if cfg.loss.mode_assignment == "winner":  # the bound holds for any c: take the winning mode's
                    kl = kl_c.gather(1, comp[winner][:, None]).mean()
        else:
            variety = ph
        point = ph
        if self.point_head is not None and use_variety:  # the config ensures the variety term is on
            # The variety samples' trajectories (one per mode in turn) and constant velocity, averaged with the
            # head's weights; the inputs detached, so this term trains the head alone.
            probs = F.softmax(self.point_head(v_h.detach()), dim=-1)  # [M, C + 1]
            weights = torch.cat([probs[:, comp], probs[:, c:]], dim=-1)  # [M, K + 1]
            candidates = torch.cat([local[:, 1:].detach(), self._constant_velocity(speed0, steps)], dim=1)
            averaged = _weighted_poses(candidates, weights / weights.sum(-1, keepdim=True))[:, 0]
            dist = torch.sqrt(((averaged[..., :2] - target) ** 2).sum(-1) + 1e-12)  # [M, T_f]
            point = (dist * m_f).sum() / valid_steps
        if self.point_latent is not None:
            point = (torch.sqrt(point_sq + 1e-12) * m_f).sum() / valid_steps
        steer = ph
        if cfg.loss.initial_steer_weight > 0 and isinstance(self.decoder, BicycleDecoder):
            steer = self._initial_steer_error(batch, inputs, sel, v_dec, speed0, delta0, axles)
        w = cfg.loss
        loss = w.gamma * l2 + w.alpha * kl + w.beta * mmd_term + w.variety_weight * variety + w.mode_weight * mode_ce
        loss = loss + w.point_weight * point + w.initial_steer_weight * steer
        return {
            "loss": loss,
            "l2": l2,
            "kl": kl,
            "mmd": mmd_term,
            "variety": variety,
            "mode_ce": mode_ce,
            "point": point,
            "steer": steer,
            "ade": ade.detach(),
        }

    def _initial_steer_error(
        self,
        batch: SceneBatch,
        inputs: _HistoryInputs,
        sel: Tensor,
        v_dec: Tensor,
        speed0: Tensor,
        delta0: Tensor,
        axles: tuple[Tensor, Tensor],
    ) -> Tensor:
        """``loss.initial_steer_weight``'s term: the mean squared error (rad^2) of the heading change over the
        first future step that the decoder's steering at t0 implies when held, over the selected agents moving
        faster than ``STEER_MIN_SPEED`` with the last two history steps and the first future step (0 if none)."""
        assert batch.future is not None and batch.future_mask is not None and isinstance(self.decoder, BicycleDecoder)
        l_f, l_r = axles
        delta = self.decoder.initial_delta(v_dec, speed0, delta0, l_f, l_r)  # [M]
        future = batch.future[sel][:, 0]  # [M, 4]
        hist, mask = inputs.history[sel], inputs.mask[sel]
        if hist.shape[1] < 2:  # no heading difference to start from, so no estimate to refine
            return speed0.new_zeros(())
        ok = batch.future_mask[sel][:, 0].bool() & mask[:, -1] & mask[:, -2] & (speed0 > STEER_MIN_SPEED)
        if not bool(ok.any()):
            return speed0.new_zeros(())
        v_mid = 0.5 * (speed0 + future[:, SPEED].clamp_min(0.0))
        implied = yaw_rate(v_mid, delta, l_f, l_r) * self.dt
        truth = wrap_angle(future[:, HEADING] - hist[:, -1, HEADING])
        return (implied - truth)[ok].square().mean()

    def point_loss(self, batch: SceneBatch) -> dict[str, Tensor]:
        """``training_loss``'s single-sample term alone (``latent.point_latent``): ``{"loss": point_weight * point,
        "point": point}``, the same values and the same gradients for ``point_latent``, ``point_decoder`` and
        ``point_encoder``, with no future encoder, posterior or K-sample decode, and the main history encoding,
        the prior and the initial dynamics under ``no_grad``. For a run that trains those parts alone (``[train]
        train_only``), where every other term's gradient is discarded: ``wagdat train`` picks it by itself there.

        Raises:
            ValueError: the model has no ``latent.point_latent``, or the batch has no ground truth.
        """
        if self.point_latent is None:
            raise ValueError("point_loss needs a model with latent.point_latent")
        if batch.future is None or batch.future_mask is None:
            raise ValueError("point_loss needs a batch with future and future_mask")
        inputs = self._history_inputs(batch)
        agent = batch.agent_mask.bool()
        fmask = batch.future_mask.bool() & agent[..., None]  # [B, N, T_f]
        sel = fmask.any(-1)  # [B, N]
        if not bool(sel.any()):
            zero = batch.history.new_zeros(())
            return {"loss": zero, "point": zero}
        future = torch.where(fmask[..., None], batch.future, torch.zeros_like(batch.future))
        steps = future.shape[2]
        origin, yaw = inputs.origin, inputs.yaw
        # the main encoding, the prior and the initial dynamics under no_grad: what training_loss detaches for this
        # term, and the frozen rest
        v_h_all, v_p_all = self._encode_history(inputs, self._context_valid(batch, inputs.patches), False)
        assert v_p_all is not None
        v_p = v_p_all[sel]  # [M, D]
        with torch.no_grad():
            means_p, _, logits_p = self._prior(v_h_all[sel])
            speed0, delta0, axles = self._agent_dynamics(batch, inputs, sel, v_h_all[sel])
        z_point = self._point_latent_sample(v_p, means_p, logits_p)  # [M, 1, Z]
        v_in = self._point_decoder_input(v_p, inputs, sel)
        local = self._decode(v_in, z_point, speed0, delta0, axles, steps, self.point_decoder)[:, 0]  # [M, T_f, 3]
        target = self._local_target(future, origin, yaw, sel)
        m_f = fmask[sel].to(target.dtype)
        dist = torch.sqrt(((local[..., :2] - target) ** 2).sum(-1) + 1e-12)  # [M, T_f]
        point = (dist * m_f).sum() / m_f.sum()
        return {"loss": self.config.loss.point_weight * point, "point": point}

    def _point_latent_sample(self, v_h: Tensor, means_p: Tensor, logits_p: Tensor) -> Tensor:
        """The single sample's latent ``[M, 1, Z]``: the likeliest mode's mean plus ``point_latent``'s offset."""
        assert self.point_latent is not None
        m, _, zdim = means_p.shape
        top = logits_p.argmax(-1)[:, None, None].expand(m, 1, zdim)
        return means_p.gather(1, top) + self.point_latent(v_h)[:, None]

    @staticmethod
    def _local_target(future: Tensor, origin: Tensor, yaw: Tensor, sel: Tensor) -> Tensor:
        """The selected agents' future positions in their t0 frames, ``[M, T_f, 2]``."""
        return rotate(future[..., XY][sel] - origin[sel][:, None], -yaw[sel][:, None])

    def extra_repr(self) -> str:
        cfg = self.config
        return f"variant={cfg.variant!r}, kind={self.info.kind!r}, dt={self.info.dt}, decoder={cfg.decoder_kind}"
