"""Configuration of the Social-WaGDAT model: frozen dataclasses, validated in ``__post_init__``.

``ModelConfig`` groups one dataclass per part of the model (features, graph, latent, decoder, loss). Files only
serialise it: ``ModelConfig.from_dict`` reads the ``[model]`` section of a training config (nested tables
``[model.features]``, ``[model.graph]``... or nothing at all) on top of a preset, ``ModelConfig.to_dict`` writes
the fully resolved config back (what checkpoints store).

Variants (``ModelConfig.variant``), as in the paper's ablation:

- ``"T"``: trajectories only (no context patches), displacement decoder;
- ``"T+C"``: with context patches, displacement decoder;
- ``"T+C-noatt"``: ``T+C`` with equal coefficients in both attention layers ("T+C w/o attention");
- ``"T+C+K"``: the full model: context and the kinematic bicycle decoder (default for vehicles);
- ``"T+C+K-noatt"``: ``T+C+K`` with equal coefficients in both attention layers (our addition: the attention
  ablation of the full model, which ``--init-from`` a trained ``T+C+K`` can start from).

Presets: ``ModelConfig.vehicles()`` (shipped default: T+C+K with the variety loss, our addition),
``ModelConfig.paper()`` (T+C+K, the paper's loss: no variety term), ``ModelConfig.pedestrians()`` (T+C with the
displacement decoder and pedestrian scales).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Literal

from wagdat.errors import UserError

Variant = Literal["T", "T+C", "T+C-noatt", "T+C+K", "T+C+K-noatt"]
# How predict turns prior draws into its K samples (LatentConfig.sample_select).
SampleSelect = Literal["iid", "kmeans", "kmedoids"]
SAMPLE_SELECTS: tuple[SampleSelect, ...] = ("iid", "kmeans", "kmedoids")
# Which sample of one agent goes with which of another (LatentConfig.sample_order).
SampleOrder = Literal["draw", "progress"]
SAMPLE_ORDERS: tuple[SampleOrder, ...] = ("draw", "progress")
# Where the prior draws' standard-normal noise comes from (LatentConfig.sample_noise).
SampleNoise = Literal["random", "sobol", "quantile", "lattice"]
SAMPLE_NOISES: tuple[SampleNoise, ...] = ("random", "sobol", "quantile", "lattice")
CANDIDATES_RANGE = (1.0, 4.0)  # latent.sample_candidates: prior draws per kept sample
VarietyNoise = Literal["random", "sobol", "quantile"]  # training's variety samples (loss.variety_noise)
VARIETY_NOISES: tuple[VarietyNoise, ...] = ("random", "sobol", "quantile")
VARIANTS: tuple[str, ...] = ("T", "T+C", "T+C-noatt", "T+C+K", "T+C+K-noatt")


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number, got {value!r}")


def _non_negative(name: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be a non-negative number, got {value!r}")


def _choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")


@dataclass(frozen=True)
class FeatureConfig:
    """State MLP, Relation MLP and Context CNN.

    Attributes:
        state_hidden: hidden width of the 3-layer State MLP (paper: 64).
        state_layers: layers of the State MLP (paper: 3).
        relation_hidden: hidden width of the 3-layer Relation MLP (paper: 64).
        relation_layers: layers of the Relation MLP (paper: 3).
        edge_dim: edge attribute size (paper: 16).
        relation_coords: ``"cartesian"`` (dx, dy in i's frame) or ``"polar"`` (distance, bearing as cos/sin).
        context_channels: output channels of the 5 conv layers; small, because the CNN runs over every valid
            (agent, step) patch and dominates the cost otherwise.
        context_strides: stride of each conv layer (16 -> 8 -> 4 -> 2 cells with the default: measured 35 % cheaper
            forward+backward than (2, 1, 2, 1, 1) on this CPU, where small convolutions cost per output pixel).
        context_kernel: conv kernel side (paper: 5, zero padding keeps the size before striding).
        context_dim: context feature size concatenated to the state feature before the node projection.
        position_scale_m: metres that map to 1.0 at the network's input (and output, for displacements).
        speed_scale_mps: m/s that map to 1.0 at the network's input.
    """

    state_hidden: int = 64
    state_layers: int = 3
    relation_hidden: int = 64
    relation_layers: int = 3
    edge_dim: int = 16
    relation_coords: Literal["cartesian", "polar"] = "cartesian"
    context_channels: tuple[int, ...] = (8, 16, 16, 16, 16)
    context_strides: tuple[int, ...] = (2, 2, 2, 1, 1)
    context_kernel: int = 5
    context_dim: int = 32
    position_scale_m: float = 10.0
    speed_scale_mps: float = 10.0

    def __post_init__(self) -> None:
        for name in ("state_hidden", "state_layers", "relation_hidden", "relation_layers", "edge_dim", "context_dim"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"features.{name} must be a positive integer, got {v!r}")
        _choice("features.relation_coords", self.relation_coords, ("cartesian", "polar"))
        object.__setattr__(self, "context_channels", tuple(self.context_channels))
        object.__setattr__(self, "context_strides", tuple(self.context_strides))
        if len(self.context_channels) != len(self.context_strides) or not self.context_channels:
            raise ValueError("features.context_channels and features.context_strides must have the same length >= 1")
        if any(not isinstance(c, int) or c < 1 for c in self.context_channels):
            raise ValueError(f"features.context_channels must be positive integers, got {self.context_channels}")
        if any(s not in (1, 2) for s in self.context_strides):
            raise ValueError(f"features.context_strides must be 1 or 2, got {self.context_strides}")
        if self.context_kernel < 1 or self.context_kernel % 2 == 0:
            raise ValueError(f"features.context_kernel must be a positive odd integer, got {self.context_kernel}")
        _positive("features.position_scale_m", self.position_scale_m)
        _positive("features.speed_scale_mps", self.speed_scale_mps)


@dataclass(frozen=True)
class GraphConfig:
    """History/future graphs, GDAT topological attention and temporal attention.

    Attributes:
        node_dim: node attribute size (paper: 64).
        edge_threshold_m: pairs farther apart than this (metres, at the same step) get no edge.
        gdat_heads: heads of the topological attention, concatenated (each gives ``node_dim / heads``).
        gdat_rounds: K, rounds of message passing (separate weights per round, shared across steps).
        gdat_residual: ``v' = LayerNorm(v + message)`` instead of ``v' = message`` (our deviation: it keeps
            the node's own state when it has no neighbour and trains faster).
        temporal_heads: heads of the temporal attention.
        temporal_merge: ``"mean"`` (average the heads' pooled vectors) or ``"concat"``.
        negative_slope: LeakyReLU slope used as ``f_act`` everywhere.
    """

    node_dim: int = 64
    edge_threshold_m: float = 30.0
    gdat_heads: int = 4
    gdat_rounds: int = 2
    gdat_residual: bool = True
    temporal_heads: int = 2
    temporal_merge: Literal["mean", "concat"] = "mean"
    negative_slope: float = 0.2

    def __post_init__(self) -> None:
        for name in ("node_dim", "gdat_heads", "gdat_rounds", "temporal_heads"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"graph.{name} must be a positive integer, got {v!r}")
        if self.node_dim % self.gdat_heads:
            raise ValueError(f"graph.node_dim ({self.node_dim}) must be divisible by gdat_heads ({self.gdat_heads})")
        _positive("graph.edge_threshold_m", self.edge_threshold_m)
        _choice("graph.temporal_merge", self.temporal_merge, ("mean", "concat"))
        _non_negative("graph.negative_slope", self.negative_slope)


@dataclass(frozen=True)
class LatentConfig:
    """The CVAE core.

    Attributes:
        latent_dim: size of z (paper: 32).
        encoder_hidden: hidden width of the 3-layer posterior MLP (paper: 128).
        encoder_layers: layers of the posterior (and conditional prior) MLP.
        prior: ``"standard"`` (N(0, I)), ``"history"`` (a Gaussian conditioned on the history encoding) or
            ``"modes"`` (our addition: a mixture of ``prior_modes`` Gaussians conditioned on the history, with
            mode weights; samples visit the modes by decreasing weight, one sample per mode while K <= modes,
            and the variety term trains the modes winner-take-all, as MM-MLP's heads are trained).
        prior_modes: the mixture's component count (``prior = "modes"`` only).
        point_head: our addition for ``prior = "modes"``: the single-sample prediction (``mode="mean"``, K = 1)
            becomes a weighted average of the modes' mean trajectories and the constant-velocity one, the
            weights an MLP of the history encoding trained on that average's ADE (``loss.point_weight``). Its
            input and the trajectories it averages are detached, so it changes nothing else the model learns;
            without it, K = 1 is the likeliest mode's mean (measured on ETH/UCY: the mode weights put almost all
            weight on one mode, whose trajectory is no better than constant velocity).
        point_latent: our addition: the single-sample prediction decodes the prior's (likeliest) mean plus an
            offset, an MLP of the history encoding (its last layer zero-initialised, so it starts as the mean),
            trained on that trajectory's ADE (``loss.point_weight``; its input and the prior's mean detached). It
            stays a decoded trajectory, so the bicycle's feasibility holds for it. Train it alone on a trained
            model with ``[train] train_only = ["point_latent"]`` and ``select = "ade_1"``.
        point_decoder: our addition, with ``point_latent``: the single sample has its own decoder, a copy of the
            main one (its weights copied from the main decoder when a run starts from a checkpoint without it),
            fed the history encoding detached, so the single sample's training reaches neither the encoder nor the
            K samples' decoder. Train it with the offset: ``train_only = ["point_latent", "point_decoder"]``.
        point_encoder: our addition, with ``point_decoder``: the single sample reads a history encoding of its own,
            a copy of the history encoder's graph attention (topological and temporal layers; copied from the
            main one when a run starts from a checkpoint without it) over the shared State, Relation and Context
            features (detached), so its training still reaches nothing the K samples use. Train it with the other
            two: ``train_only = ["point_latent", "point_decoder", "point_encoder"]``.
        mmd_kernel: ``"rbf"`` or ``"imq"`` (inverse multiquadric, as in Wasserstein auto-encoders).
        mmd_bandwidth: kernel scale ``sigma^2`` per latent dimension (the kernel uses ``2 * dim * sigma^2``).
        sample_select: how ``predict`` turns prior draws into its K samples (inference only; training is the
            same): ``"iid"`` (the paper's: K independent draws), ``"kmeans"`` (our addition: draw
            ``ceil(sample_candidates * K)`` and keep the medoids of a K-means clustering of their positions,
            ``wagdat.selection``; the samples then cover the distribution instead of crowding at its mode, at the
            cost of decoding more of them; K = 1 with ``mode="mean"`` is unchanged) or ``"kmedoids"`` (our
            addition: the same draws, keeping the K that leave the candidates the least average displacement to
            their nearest kept one, best-of-K ADE of the model's own distribution; it gains most from more
            candidates, RESULTS.md "Sample selection by K-medoids").
        sample_candidates: the candidates per kept sample for ``sample_select = "kmeans"`` or ``"kmedoids"``, 1 to
            4 (1: i.i.d.; measured on validation, K-means levels off by 1.6-2, K-medoids gains up to 3.2, while the
            decoding cost grows linearly and the selection's memory with the square: S x S distances per agent).
        sample_order: the order of each agent's K samples, which makes the scene's k-th samples one joint
            hypothesis (inference only): ``"draw"`` (the paper's: as drawn, or as the selection keeps them; the
            agents' samples are paired at random) or ``"progress"`` (our addition: by distance travelled over the
            horizon, shortest first, so the k-th joint hypothesis has every agent at the same rank of its own
            speed distribution: a follower's slow futures go with its leader's slow ones). Each agent's set of
            samples is the same either way (minADE_K, KDE-NLL, feasibility unchanged); what changes is how often
            the k-th samples of two agents collide: on 96 validation scenes per network, cross-collision fell
            from 0.0155 / 0.0075 / 0.0032 to 0.0118 / 0.0056 / 0.0024 (RA / UI / HR, benchmarks/sample_order.py).
        sample_noise: where the prior draws' N(0, I) noise comes from (inference only): ``"random"`` (the
            paper's: independent draws) or ``"sobol"`` (our addition: randomised quasi-Monte Carlo, an agent's
            draws a scrambled Sobol' point set, ``wagdat.qmc``; each draw is still N(0, I), but the set covers the
            prior evenly instead of clumping). On the SUMO validation scenes it lowered minADE_20 of i.i.d. draws
            by 7-12 % and, under K-means selection, let fewer candidates (x1.6) do better than twice as many
            random ones (RESULTS.md, "Prior noise"); or ``"quantile"`` (our addition: Sobol' noise whose column along
            each agent's principal latent axis, the one the decoder's input weights times the prior's standard
            deviation make largest, is a fixed design between the midpoint quantiles and the K-median quantizer
            of N(0, 1), ``wagdat.qmc.quantile_points``: for the nearly one-dimensional trained latent that covers
            the decoded distribution the way selection from more candidates does, without decoding them; RESULTS.md
            "Quantile noise"); or ``"lattice"`` (our addition: ``"quantile"`` with the second most sensitive axis
            set to the same design, paired with the first by a rank-1 Fibonacci lattice, ``wagdat.qmc.
            with_lattice_axes``; tried, not shipped: on validation 0.2-1.1 % lower minADE_20, on test within the
            noise, RESULTS.md "Lattice noise"). The designs' draws are no longer a random sample of the prior.
            Neither design with ``prior = "modes"``, whose draws visit the modes in turn.
    """

    latent_dim: int = 32
    encoder_hidden: int = 128
    encoder_layers: int = 3
    prior: Literal["standard", "history", "modes"] = "history"
    prior_modes: int = 20
    point_head: bool = False
    point_latent: bool = False
    point_decoder: bool = False
    point_encoder: bool = False
    mmd_kernel: Literal["rbf", "imq"] = "imq"
    mmd_bandwidth: float = 1.0
    sample_select: SampleSelect = "iid"
    sample_candidates: float = 2.0
    sample_order: SampleOrder = "draw"
    sample_noise: SampleNoise = "random"

    def __post_init__(self) -> None:
        for name in ("latent_dim", "encoder_hidden", "encoder_layers", "prior_modes"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"latent.{name} must be a positive integer, got {v!r}")
        _choice("latent.prior", self.prior, ("standard", "history", "modes"))
        if not isinstance(self.point_head, bool):
            raise ValueError(f"latent.point_head must be true or false, got {self.point_head!r}")
        if self.point_head and self.prior != "modes":
            raise ValueError(f"latent.point_head needs latent.prior = 'modes' (got {self.prior!r})")
        if not isinstance(self.point_latent, bool):
            raise ValueError(f"latent.point_latent must be true or false, got {self.point_latent!r}")
        if self.point_latent and (self.point_head or self.prior == "standard"):
            raise ValueError("latent.point_latent needs a conditional prior and excludes latent.point_head")
        if not isinstance(self.point_decoder, bool):
            raise ValueError(f"latent.point_decoder must be true or false, got {self.point_decoder!r}")
        if self.point_decoder and not self.point_latent:
            raise ValueError("latent.point_decoder needs latent.point_latent")
        if not isinstance(self.point_encoder, bool):
            raise ValueError(f"latent.point_encoder must be true or false, got {self.point_encoder!r}")
        if self.point_encoder and not self.point_decoder:
            raise ValueError("latent.point_encoder needs latent.point_decoder")
        _choice("latent.mmd_kernel", self.mmd_kernel, ("rbf", "imq"))
        _positive("latent.mmd_bandwidth", self.mmd_bandwidth)
        _choice("latent.sample_select", self.sample_select, SAMPLE_SELECTS)
        if isinstance(self.sample_candidates, bool) or not isinstance(self.sample_candidates, int | float):
            raise ValueError(f"latent.sample_candidates must be a number, got {self.sample_candidates!r}")
        if not CANDIDATES_RANGE[0] <= self.sample_candidates <= CANDIDATES_RANGE[1]:
            low, high = CANDIDATES_RANGE
            raise ValueError(f"latent.sample_candidates must be in [{low:g}, {high:g}], got {self.sample_candidates!r}")
        _choice("latent.sample_order", self.sample_order, SAMPLE_ORDERS)
        _choice("latent.sample_noise", self.sample_noise, SAMPLE_NOISES)
        if self.sample_noise in ("quantile", "lattice") and self.prior == "modes":
            # The design spreads an agent's draws along one axis of one Gaussian; the mixture's draws visit its
            # modes in turn, so there is no such set of draws to spread.
            raise ValueError(
                f"latent.sample_noise = {self.sample_noise!r} needs a single-Gaussian prior ('standard' or 'history')"
            )
        if self.sample_noise == "lattice" and self.latent_dim < 2:
            raise ValueError("latent.sample_noise = 'lattice' needs latent.latent_dim >= 2 (it designs two axes)")


@dataclass(frozen=True)
class DecoderConfig:
    """GRU decoder, saturation and the kinematic bicycle cell.

    Attributes:
        hidden: GRU hidden size (paper: 128).
        input_every_step: feed ``[v_h || z]`` at every step (``False``: first step only, then zeros, per paper).
        max_accel_mps2: saturation bound of the acceleration, m/s^2.
        max_decel_mps2: saturation bound of the braking deceleration (positive number), m/s^2.
        max_steer_rate_rps: saturation bound of the steering-angle rate, rad/s.
        max_steer_rad: bound of the steering angle state, rad.
        steer_rate_bound: ``"lateral_jerk"`` (default) scales the steering rate by the speed-dependent steering
            bound over ``max_steer_rad``, so its effect on the lateral motion does not grow with ``v^2``;
            ``"fixed"``: the rate is ``max_steer_rate_rps`` at any speed, what checkpoints before format 3 were
            trained with (``wagdat.dynamics``; needs ``max_lateral_accel_mps2`` > 0 to have an effect).
        max_lateral_accel_mps2: the steering bound shrinks with speed to keep ``v^2 tan(delta) / wheelbase``
            below this, m/s^2 (0: no speed-dependent bound). Our addition, see ``wagdat.dynamics``.
        max_yaw_rate_rps: the steering bound also shrinks with speed to keep the yaw rate ``v tan(delta) /
            wheelbase`` below this, rad/s (0: none, the default, what checkpoints before it were trained with).
            With it a higher ``max_lateral_accel_mps2`` can follow SUMO's roundabout turns (RESULTS.md) while the
            samples stay within ``wagdat.metrics.KinematicLimits``' yaw-rate bound.
        initial_steer_offset_rad: with a value > 0 the steering angle at t0 (not observed; estimated from the last
            heading difference) gets a learned offset within +-this (times the speed's steering bound over
            ``max_steer_rad``), from the history encoding (the same for every sample of an agent), clipped to the
            speed's steering bound (0: the estimate alone, the default, what checkpoints before it decode with).
            Measured on the roundabout (RESULTS.md, "Initial steering"): the best control sequence fitted to the
            truth's first second errs by 0.06 m from the estimate, 0.02 m with a free initial steering.
        initial_steer_hidden: with a value > 0 the estimated steering angle at t0 is first refined by an MLP of
            this many hidden units (three layers) reading the history encoding (detached) and the agent's own
            heading differences, speeds and estimate, which may move it anywhere within the speed's steering bound
            (``2 * bound * tanh(.)``, clipped; the last layer zero-initialised, so a warm start decodes as before;
            ``initial_steer_offset_rad``'s offset still applies after it). Our addition: an MLP on the shipped
            model's frozen history encoding predicts the heading change of the truth's first step to 0.011 rad
            on the roundabout, where the one the model's initial steering implies errs by 0.078 rad
            (``benchmarks/initial_steering.py``; RESULTS.md, "The initial steering is in the encoding"). Train it
            with ``loss.initial_steer_weight``. Trained into the shipped weights (``vehicles_ft31_*.toml``):
            minADE_20 at 1 s -8 / -5 / -3 % on RA / UI / HR, at 5 s worse after one and two epochs; not shipped.
        substeps: integration sub-steps of the bicycle cell per prediction step.
        default_rear_axle_m: half the wheelbase when the vehicle length is unknown, metres.
        axle_length_fraction: half the wheelbase as a fraction of the vehicle length (wheelbase = 2x).
        reference_point: the point of the vehicle whose position the bicycle integrates: ``"rear_axle"``
            (``l_r = 0``: its velocity follows the heading) or ``"centre"`` (``l_f = l_r``: the velocity leaves
            the heading by the slip angle in turns). The positions are vehicle centres either way; the choice is
            which kinematics they follow. SUMO's centres move along their heading (measured on the test split:
            mean slip of turning vehicles -0.008 rad, where ``"centre"`` imposes 0.087 rad, 0.31 m sideways per
            0.5 s step), so ``"rear_axle"`` is the default; checkpoints saved before this option decode with
            ``"centre"``, what they were trained with.
        first_step_steer_rate_scale: the first prediction step's steering-rate bound times this (1: as every
            step; the later steps keep ``max_steer_rate_rps``): a faster first correction of the estimated initial
            steering, which halves the bicycle's best fitted first second on the roundabout at 3
            (``benchmarks/bicycle_fit.py --first-step-steer-rate-scale 3``). The steering angle itself stays within
            its bound, so the samples' kinematic feasibility does not change. Written as ``scale * bound *
            tanh(raw / scale)``: the same slope at 0 as the other steps. Two epochs from the shipped weights at 3
            (``vehicles_ft28_first3.toml``): minADE_20 -3.5 % at 5 s on the roundabout; a soup of five such
            fine-tunes (``vehicles_ft29_*.toml``) -2.6 % there, -0.9 % on the intersection, +2.8 % on the highway
            (RESULTS.md, "A soup with the faster first step").
        early_control_steps: with a value E > 0 a linear map of the decoder's input (the history encoding and the
            sample's latent) is added to the GRU's raw controls (acceleration, steering rate) of the first E
            prediction steps, before the saturation, so the bounds hold as before (zero-initialised: a warm start
            decodes as before). Our addition, session 33: the samples of a turning vehicle share their sideways
            error over the first second (they spread 0.22 m at 1 s on the roundabout, MM-MLP's 1.56 m), and the
            GRU, fed the latent once before ten steps, varies its first controls little with it; this map lets the
            latent set them directly. Trained alone on the variety term from the shipped weights
            (``vehicles_ft33_early_control*.toml``; RESULTS.md, "Early controls from the latent"): over the first
            second alone (``loss.variety_steps = 2``) it took 8-22 % off the 1-s error and at least doubled the 5-s
            one; over the whole horizon at a rate of 1e-3 it jittered (worse), at 1e-4 it gained 0.3 / 2.4 / 2.4 %
            at 5 s on RA / UI / HR after two epochs (the whole test split): shipped since session 34 (E = 2).
        kinematic_skip: the main decoder also reads the agent's own history in its t0 frame (per observed step the
            position / 10 m, the heading relative to t0's, the speed / 10 m/s and the step's mask) through a
            linear layer added to the history encoding it decodes from (zero-initialised: a warm start decodes
            as before). Our addition, to test whether the pooled graph encoding carries the turn's trend
            (tightening or unwinding) poorly, as MM-MLP reads it from the same numbers: two epochs from the
            shipped weights moved nothing (``vehicles_ft28_skip.toml``, RESULTS.md).
        nomap_decoder: the K samples of agents in a scene without a context map (``context_valid`` False, or no
            patches at all: a network the service holds no map for) come from a decoder of their own, a copy of
            the main one (its weights copied from the main decoder when a run starts from a checkpoint without
            it); scenes with a map decode as before. Our addition, session 36: each decoder round trained with
            the map moved the held-out town, which has none, the wrong way, while the decoder trained on scenes
            without their patches alone took 2.2 % off its minADE_20 (RESULTS.md, "A decoder for networks
            without a map"). Train it alone with a high context dropout: ``train_only = ["nomap_decoder"]``,
            ``context_dropout = 0.99`` (``vehicles_ft36_nomap_decoder.toml``). Needs a variant with context.
        displacement_cv_residual: the displacement decoder predicts the residual on top of the constant-velocity
            displacement (our addition: it starts training from a sane prior).
        heading_min_step_m: the displacement decoder keeps the previous heading when a step moves less than this
            (metres), because the direction of a tiny displacement is noise.
    """

    hidden: int = 128
    input_every_step: bool = False
    max_accel_mps2: float = 4.0
    max_decel_mps2: float = 8.0
    max_steer_rate_rps: float = 1.0
    max_steer_rad: float = 0.6
    steer_rate_bound: Literal["lateral_jerk", "fixed"] = "lateral_jerk"
    max_lateral_accel_mps2: float = 4.0
    max_yaw_rate_rps: float = 0.0
    initial_steer_offset_rad: float = 0.0
    initial_steer_hidden: int = 0
    substeps: int = 2
    default_rear_axle_m: float = 1.35
    axle_length_fraction: float = 0.3
    reference_point: Literal["rear_axle", "centre"] = "rear_axle"
    first_step_steer_rate_scale: float = 1.0
    early_control_steps: int = 0
    kinematic_skip: bool = False
    nomap_decoder: bool = False
    displacement_cv_residual: bool = True
    heading_min_step_m: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.hidden, int) or self.hidden < 1:
            raise ValueError(f"decoder.hidden must be a positive integer, got {self.hidden!r}")
        if not isinstance(self.substeps, int) or self.substeps < 1:
            raise ValueError(f"decoder.substeps must be a positive integer, got {self.substeps!r}")
        steps = self.early_control_steps
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(
                f"decoder.early_control_steps must be a non-negative integer, got {self.early_control_steps!r}"
            )
        if not isinstance(self.nomap_decoder, bool):
            raise ValueError(f"decoder.nomap_decoder must be true or false, got {self.nomap_decoder!r}")
        if not isinstance(self.initial_steer_hidden, int) or self.initial_steer_hidden < 0:
            raise ValueError(
                f"decoder.initial_steer_hidden must be a non-negative integer, got {self.initial_steer_hidden!r}"
            )
        for name in (
            "max_accel_mps2",
            "max_decel_mps2",
            "max_steer_rate_rps",
            "first_step_steer_rate_scale",
            "default_rear_axle_m",
            "axle_length_fraction",
        ):
            _positive(f"decoder.{name}", getattr(self, name))
        _positive("decoder.max_steer_rad", self.max_steer_rad)
        if self.max_steer_rad >= math.pi / 2:
            raise ValueError(f"decoder.max_steer_rad must be below pi/2, got {self.max_steer_rad}")
        _non_negative("decoder.heading_min_step_m", self.heading_min_step_m)
        _non_negative("decoder.max_lateral_accel_mps2", self.max_lateral_accel_mps2)
        _non_negative("decoder.max_yaw_rate_rps", self.max_yaw_rate_rps)
        _non_negative("decoder.initial_steer_offset_rad", self.initial_steer_offset_rad)
        _choice("decoder.reference_point", self.reference_point, ("rear_axle", "centre"))
        _choice("decoder.steer_rate_bound", self.steer_rate_bound, ("lateral_jerk", "fixed"))


@dataclass(frozen=True)
class LossConfig:
    """``loss = gamma * L2 + alpha * KL + beta * MMD + variety_weight * variety``.

    Attributes:
        gamma: weight of the reconstruction L2 (mean squared position error over valid future steps, m^2).
        alpha: weight of KL(q(z|x,y) || p(z|y)).
        beta: weight of MMD(q(z|y), p(z|y)) between the batch's posterior and prior samples.
        variety_weight: weight of the best-of-K (Social-GAN "variety") L2 over prior samples (our addition;
            0 disables it and skips its decoding cost).
        variety_samples: K_train, the prior samples drawn for the variety term (with ``latent.prior = "modes"``
            they visit the modes in turn: K_train = the mode count trains each mode once per step).
        variety_distance: what the variety term averages over the future steps: ``"squared"`` (the squared
            position error, m^2) or ``"euclidean"`` (the distance, m: the ADE that best-of-K reports and MM-MLP's
            winner-take-all loss).
        variety_final_weight: add this times the error at the last valid future step to each sample's variety
            error (which sample wins, and what it is trained on): 0 (default) is the mean over the steps alone;
            1 weighs the final displacement as much as the average one.
        variety_early_weight: weigh the earlier future steps more in each sample's variety error: the first
            step's weight is ``1 + variety_early_weight``, falling linearly to 1 at the last step (a weighted mean,
            so the scale stays metres or m^2); 0 (default): every step alike.
        variety_steps: with a value N > 0 the variety term scores the first N future steps only (the best of K
            over those steps); 0 (default): the whole horizon. Our addition, for session 33's probe of the first
            second (``vehicles_ft33_early_control_first.toml``).
        variety_noise: the variety samples' prior noise, as ``latent.sample_noise`` for inference: ``"random"``
            (independent draws), ``"sobol"`` (a scrambled Sobol' set per agent, so training's best-of-K sees the
            stratified draws inference makes with ``latent.sample_noise = "sobol"``) or ``"quantile"`` (that set
            with the fixed design along each agent's principal latent axis, as ``latent.sample_noise =
            "quantile"`` draws; a single-Gaussian prior only).
        mode_weight: weight of the cross-entropy between the prior's mode weights and the variety term's
            winning mode (``latent.prior = "modes"`` only; MM-MLP's ``classification_weight``).
        mode_assignment: which mode c the mixture's KL bound ``KL(q || p_c) - log pi_c`` takes: ``"posterior"``
            (the one that minimises it) or ``"winner"`` (the variety term's best sample's mode, so the posterior,
            that mode and the mode weights all follow the sample that explains the future best; without the
            variety term the minimum is used). Measured on ETH/UCY (RESULTS.md): ``"winner"`` collapses the modes
            (the winner's cross-entropy sits at log 20, validation minADE_20 0.29 against 0.23 after 2 epochs).
        point_weight: weight of the point head's ADE (``latent.point_head``; its gradient reaches the head alone)
            or of the point latent's (``latent.point_latent``).
        kl_free_bits: "free bits" (Kingma et al. 2016): the KL term becomes ``sum_d max(kl_free_bits,
            mean_batch KL_d)`` over the latent's dimensions d, so a dimension whose posterior carries less than
            this many nats gets no pull towards the prior (0, the default: the plain KL). A single-Gaussian
            prior only (``latent.prior`` ``"standard"`` or ``"history"``).
        initial_steer_weight: weight of the initial steering's term (0, the default: none): the mean squared
            difference (rad^2) between the heading change over the first future step that the decoder's steering
            angle at t0 implies when held (``dynamics.yaw_rate`` at the step's mean speed, times dt) and the
            truth's, over the agents faster than 0.6 m/s whose last two history steps and first future step are
            observed. It trains
            ``decoder.initial_steer_hidden``'s MLP towards the physical steering, which the best-of-K term reaches
            only through a decoder trained to correct a wrong one. The bicycle decoder only.
    """

    gamma: float = 1.0
    alpha: float = 0.5
    beta: float = 1.0
    variety_weight: float = 1.0
    variety_samples: int = 4
    variety_distance: Literal["squared", "euclidean"] = "squared"
    variety_final_weight: float = 0.0
    variety_early_weight: float = 0.0
    variety_steps: int = 0
    mode_weight: float = 0.1
    mode_assignment: Literal["posterior", "winner"] = "posterior"
    point_weight: float = 1.0
    variety_noise: VarietyNoise = "random"
    kl_free_bits: float = 0.0
    initial_steer_weight: float = 0.0

    def __post_init__(self) -> None:
        _choice("loss.variety_distance", self.variety_distance, ("squared", "euclidean"))
        _choice("loss.variety_noise", self.variety_noise, VARIETY_NOISES)
        _choice("loss.mode_assignment", self.mode_assignment, ("posterior", "winner"))
        names = (
            "gamma",
            "alpha",
            "beta",
            "variety_weight",
            "variety_final_weight",
            "variety_early_weight",
            "mode_weight",
            "point_weight",
            "kl_free_bits",
            "initial_steer_weight",
        )
        for name in names:
            _non_negative(f"loss.{name}", getattr(self, name))
        if not isinstance(self.variety_samples, int) or self.variety_samples < 1:
            raise ValueError(f"loss.variety_samples must be a positive integer, got {self.variety_samples!r}")
        steps = self.variety_steps
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"loss.variety_steps must be a non-negative integer, got {steps!r}")


_SECTIONS: dict[str, type] = {
    "features": FeatureConfig,
    "graph": GraphConfig,
    "latent": LatentConfig,
    "decoder": DecoderConfig,
    "loss": LossConfig,
}


@dataclass(frozen=True)
class ModelConfig:
    """The whole Social-WaGDAT configuration.

    Attributes:
        variant: ``"T"``, ``"T+C"``, ``"T+C-noatt"``, ``"T+C+K"`` or ``"T+C+K-noatt"`` (see the module docstring).
        features, graph, latent, decoder, loss: the parts' configs.
    """

    variant: Variant = "T+C+K"
    features: FeatureConfig = field(default_factory=FeatureConfig)
    graph: GraphConfig = field(default_factory=GraphConfig)
    latent: LatentConfig = field(default_factory=LatentConfig)
    decoder: DecoderConfig = field(default_factory=DecoderConfig)
    loss: LossConfig = field(default_factory=LossConfig)

    def __post_init__(self) -> None:
        _choice("variant", self.variant, VARIANTS)
        for name, cls in _SECTIONS.items():
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"{name} must be a {cls.__name__}, got {type(getattr(self, name)).__name__}")
        if self.latent.point_head and self.loss.variety_weight <= 0:
            raise ValueError("latent.point_head trains on the variety term's samples: loss.variety_weight must be > 0")
        if self.loss.kl_free_bits > 0 and self.latent.prior == "modes":
            raise ValueError("loss.kl_free_bits needs a single-Gaussian prior (latent.prior 'standard' or 'history')")
        if self.loss.variety_noise == "quantile" and self.latent.prior == "modes":
            raise ValueError(
                "loss.variety_noise = 'quantile' needs a single-Gaussian prior (latent.prior 'standard' or 'history')"
            )
        bicycle_only = {
            "decoder.initial_steer_hidden": self.decoder.initial_steer_hidden > 0,
            "loss.initial_steer_weight": self.loss.initial_steer_weight > 0,
            "decoder.early_control_steps": self.decoder.early_control_steps > 0,
        }
        if self.decoder.nomap_decoder and not self.uses_context:
            raise ValueError("decoder.nomap_decoder decodes the scenes without a context map: variant 'T' reads none")
        used = [name for name, on in bicycle_only.items() if on]
        if used and self.decoder_kind != "bicycle":
            raise ValueError(
                f"{' and '.join(used)} act on the bicycle decoder's controls: "
                f"variant {self.variant!r} decodes displacements (use T+C+K)"
            )

    # Derived switches: the variant is the single source of truth.
    @property
    def uses_context(self) -> bool:
        """Whether the model reads context patches (every variant but ``T``)."""
        return self.variant != "T"

    @property
    def uses_attention(self) -> bool:
        """``False`` for the ``-noatt`` variants: equal coefficients in both attention layers."""
        return not self.variant.endswith("-noatt")

    @property
    def decoder_kind(self) -> Literal["bicycle", "displacement"]:
        """``"bicycle"`` for ``T+C+K`` and ``T+C+K-noatt``, ``"displacement"`` otherwise."""
        return "bicycle" if self.variant.startswith("T+C+K") else "displacement"

    # Presets.
    @classmethod
    def vehicles(cls, variant: Variant = "T+C+K") -> ModelConfig:
        """The shipped default for vehicles: the paper's model plus the variety loss."""
        return cls(variant=variant)

    @classmethod
    def paper(cls, variant: Variant = "T+C+K") -> ModelConfig:
        """The paper's configuration: no variety term, standard normal prior."""
        return cls(
            variant=variant,
            latent=LatentConfig(prior="standard"),
            loss=LossConfig(variety_weight=0.0),
        )

    @classmethod
    def pedestrians(cls, variant: Variant = "T+C") -> ModelConfig:
        """Pedestrians: displacement decoder, metre-scale inputs, a 5 m interaction radius."""
        if variant in ("T+C+K", "T+C+K-noatt"):
            raise ValueError("the bicycle decoder (T+C+K) is for vehicles; pedestrians use T, T+C or T+C-noatt")
        return cls(
            variant=variant,
            features=FeatureConfig(position_scale_m=2.0, speed_scale_mps=2.0),
            graph=GraphConfig(edge_threshold_m=5.0),
        )

    @classmethod
    def preset(cls, name: str, variant: Variant | None = None) -> ModelConfig:
        """A preset by name: ``vehicles``, ``paper`` or ``pedestrians``."""
        presets = {"vehicles": cls.vehicles, "paper": cls.paper, "pedestrians": cls.pedestrians}
        if name not in presets:
            raise ValueError(f"preset must be one of {', '.join(map(repr, presets))}, got {name!r}")
        return presets[name]() if variant is None else presets[name](variant)

    # Serialisation.
    def to_dict(self) -> dict[str, Any]:
        """The fully resolved config as a JSON/TOML-friendly dict (tuples become lists)."""
        out: dict[str, Any] = {"variant": self.variant}
        for name in _SECTIONS:
            section = dataclasses.asdict(getattr(self, name))
            out[name] = {k: list(v) if isinstance(v, tuple) else v for k, v in section.items()}
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, default_preset: str = "vehicles") -> ModelConfig:
        """Build from a (partial) dict on top of a preset.

        Keys: ``preset`` (``vehicles``/``paper``/``pedestrians``, default ``default_preset``), ``variant``, the
        section tables ``features``, ``graph``, ``latent``, ``decoder``, ``loss`` (each partial), and ``name``
        (the registry name, ignored here).

        Raises:
            UserError: unknown keys or bad values, naming the key (``model.decoder.substeps: ...``).
        """
        data = dict(data)
        data.pop("name", None)
        preset = data.pop("preset", default_preset)
        known = {"variant", *_SECTIONS}
        unknown = sorted(set(data) - known)
        if unknown:
            raise UserError(f"model: unknown key(s) {', '.join(unknown)} (known: preset, {', '.join(sorted(known))})")
        try:
            variant = data.get("variant")
            base = cls.preset(str(preset), variant) if variant is not None else cls.preset(str(preset))
            updates: dict[str, Any] = {}
            for name, section_cls in _SECTIONS.items():
                if name not in data:
                    continue
                values = data[name]
                if not isinstance(values, dict):
                    raise ValueError(f"{name} must be a table of options, got {type(values).__name__}")
                names = {f.name for f in fields(section_cls)}
                bad = sorted(set(values) - names)
                if bad:
                    raise ValueError(f"{name}: unknown key(s) {', '.join(bad)} (known: {', '.join(sorted(names))})")
                updates[name] = replace(getattr(base, name), **values)
            return replace(base, **updates)
        except (ValueError, TypeError) as exc:
            raise UserError(f"model config: {exc}") from None
