"""Trajectory-prediction metrics: pure functions of tensors, masks everywhere.

Shapes (B scenes, N agents, K samples, T predicted steps):

- ``samples`` [B, N, K, T, 2 or 3]: predicted x, y (and heading) in metres / radians (``layout.POSE_FIELDS``).
- ``truth`` [B, N, T, >=2]: ground truth whose first two features are x, y (``layout.XY``).
- ``mask`` [B, N, T]: valid ground-truth steps; ``agent_mask`` [B, N]: real agents.

Every metric returns a ``MetricResult``: per-item values with a validity mask beside them (waymax style), so a
whole test set is aggregated from sums and counts (``MetricAccumulator``) rather than from means of means.
Masked agents and steps never enter a value: their entries are 0 and ``valid`` is ``False``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import torch
from torch import Tensor
from tqdm import tqdm

from wagdat.layout import HEADING, XY, AgentKind

# Trajectron++ clips the per-step log-density at this lower bound so one wild sample set cannot dominate.
KDE_LOG_PDF_LOWER_BOUND = -20.0
# Regularises the KDE covariance (m^2): deterministic predictors give identical samples, whose covariance is
# singular; scipy would raise, we add this isotropic jitter and the clip above then bounds the NLL.
KDE_COVARIANCE_JITTER = 1e-6


@dataclass(frozen=True)
class MetricResult:
    """Per-item metric values and their validity.

    Attributes:
        value: [...] float values (0 where invalid).
        valid: [...] bool, same shape: which items count.
    """

    value: Tensor
    valid: Tensor

    def __post_init__(self) -> None:
        if self.value.shape != self.valid.shape:
            raise ValueError(f"value {tuple(self.value.shape)} and valid {tuple(self.valid.shape)} differ")

    def total(self) -> float:
        """Sum of the valid values."""
        return float(self.value.double()[self.valid].sum())

    def count(self) -> int:
        """Number of valid items."""
        return int(self.valid.sum())

    def mean(self) -> float:
        """Mean over the valid items (NaN when there are none)."""
        n = self.count()
        return self.total() / n if n else math.nan


@dataclass(frozen=True)
class Displacement:
    """Per-agent results of ``min_ade_fde``; each field [B, N].

    Attributes:
        min_ade: minADE_K, the mean displacement over valid steps of the best sample (best by ADE).
        fde_of_best: FDE of that same sample (the ETH/UCY / Social-GAN protocol: "minADE/minFDE" there usually
            means both errors of the ADE-best sample).
        min_fde: minFDE_K, the smallest final displacement over samples, chosen independently of ADE (the
            Trajectron++ / nuScenes convention).
        best: index of the ADE-best sample (int64).
        valid: the agent has at least one valid ground-truth step within the horizon.
        complete: its step at the horizon is valid (``False``: FDE was taken at an earlier last valid step).
    """

    min_ade: Tensor
    fde_of_best: Tensor
    min_fde: Tensor
    best: Tensor
    valid: Tensor
    complete: Tensor

    def result(self, name: str) -> MetricResult:
        """``MetricResult`` of one field (``min_ade``, ``fde_of_best`` or ``min_fde``)."""
        return MetricResult(getattr(self, name), self.valid)


def _check(samples: Tensor, truth: Tensor, mask: Tensor) -> None:
    if samples.dim() != 5 or samples.shape[-1] < 2:
        raise ValueError(f"samples must be [B, N, K, T, 2 or 3], got {tuple(samples.shape)}")
    b, n, _, t, _ = samples.shape
    if truth.dim() != 4 or truth.shape[:2] != (b, n) or truth.shape[2] < t or truth.shape[-1] < 2:
        raise ValueError(f"truth must be [{b}, {n}, >={t}, >=2], got {tuple(truth.shape)}")
    if mask.shape != truth.shape[:3]:
        raise ValueError(f"mask must be {tuple(truth.shape[:3])}, got {tuple(mask.shape)}")


def _horizon(samples: Tensor, horizon_steps: int | None) -> int:
    t = samples.shape[3]
    if horizon_steps is None:
        return t
    if not 1 <= horizon_steps <= t:
        raise ValueError(f"horizon_steps must be in 1..{t}, got {horizon_steps}")
    return horizon_steps


def displacement_errors(samples: Tensor, truth: Tensor, mask: Tensor, horizon_steps: int | None = None) -> Tensor:
    """Euclidean error of every sample at every step up to the horizon.

    Returns:
        [B, N, K, H] metres, 0 at masked steps.
    """
    _check(samples, truth, mask)
    h = _horizon(samples, horizon_steps)
    err = torch.linalg.vector_norm(samples[:, :, :, :h, :2] - truth[:, :, None, :h, XY], dim=-1)  # [B, N, K, H]
    return torch.where(mask[:, :, None, :h], err, torch.zeros_like(err))


def last_valid_step(mask: Tensor) -> Tensor:
    """Index of the last ``True`` of ``mask [..., T]`` along its last axis (0 where there is none): ``[...]``."""
    steps = torch.arange(mask.shape[-1], device=mask.device)
    return torch.where(mask, steps, torch.full_like(steps, -1)).amax(-1).clamp(min=0)


def min_ade_fde(samples: Tensor, truth: Tensor, mask: Tensor, horizon_steps: int | None = None) -> Displacement:
    """minADE_K and minFDE_K per agent, over the first ``horizon_steps`` steps.

    Agents whose future is partly masked are scored on their valid steps; their FDE is taken at the last valid
    step within the horizon and ``complete`` is ``False`` for them. Agents with no valid step are invalid.

    Args:
        samples: [B, N, K, T, 2 or 3].
        truth: [B, N, >=T, >=2].
        mask: [B, N, >=T] valid ground-truth steps (agent padding included: a padding agent has no valid step).
        horizon_steps: H in 1..T (default T): "at 2 s" uses the first round(2 / dt) steps.

    Returns:
        ``Displacement`` with [B, N] fields.
    """
    h = _horizon(samples, horizon_steps)
    return min_ade_fde_of_errors(displacement_errors(samples, truth, mask, h), mask[:, :, :h])


def min_ade_fde_of_errors(err: Tensor, m: Tensor) -> Displacement:
    """``min_ade_fde`` from the displacement errors: ``err [B, N, K, H]`` (``displacement_errors``) and the valid
    steps ``m [B, N, H]`` of the same horizon. Several horizons' scores then share one ``displacement_errors`` of
    the longest (its first H steps are those of horizon H)."""
    n_valid = m.sum(-1)  # [B, N]
    valid = n_valid > 0
    ade = err.sum(-1) / n_valid.clamp(min=1)[:, :, None]  # [B, N, K]
    min_ade, best = ade.min(dim=-1)  # [B, N]
    last = last_valid_step(m)  # [B, N]
    k = err.shape[2]
    fde = err.gather(-1, last[:, :, None, None].expand(-1, -1, k, 1)).squeeze(-1)  # [B, N, K]
    fde_of_best = fde.gather(-1, best[..., None]).squeeze(-1)
    zero = torch.zeros_like(min_ade)
    return Displacement(
        min_ade=torch.where(valid, min_ade, zero),
        fde_of_best=torch.where(valid, fde_of_best, zero),
        min_fde=torch.where(valid, fde.amin(-1), zero),
        best=best,
        valid=valid,
        complete=valid & m[:, :, -1],
    )


def miss_rate(
    samples: Tensor, truth: Tensor, mask: Tensor, threshold: float = 2.0, horizon_steps: int | None = None
) -> MetricResult:
    """Whether each agent's best final displacement (``min_fde``) exceeds ``threshold`` metres.

    Returns:
        [B, N] values 1.0 (miss) or 0.0; ``.mean()`` is the miss rate over valid agents.
    """
    d = min_ade_fde(samples, truth, mask, horizon_steps)
    return MetricResult((d.min_fde > threshold).to(samples.dtype) * d.valid, d.valid)


def kde_nll(samples: Tensor, truth: Tensor, mask: Tensor, horizon_steps: int | None = None) -> MetricResult:
    """Negative log-likelihood of the ground truth under a Gaussian KDE of the samples (Trajectron++'s KDE NLL).

    Per agent and step, the K sampled positions define a Gaussian kernel density whose kernel covariance is the
    samples' covariance (unbiased, as ``numpy.cov``) times Scott's factor squared, ``K ** (-2 / (d + 4))`` with
    d = 2, exactly as ``scipy.stats.gaussian_kde``; ``KDE_COVARIANCE_JITTER`` is added to its diagonal. The
    log-density of the true position is clipped below at ``KDE_LOG_PDF_LOWER_BOUND`` and the NLL is averaged
    over the agent's valid steps. Needs K >= 2.

    Returns:
        [B, N] nats per step; valid where the agent has a valid step.
    """
    _check(samples, truth, mask)
    h = _horizon(samples, horizon_steps)
    k = samples.shape[2]
    if k < 2:
        raise ValueError("kde_nll needs at least 2 samples")
    pts = samples[:, :, :, :h, :2].double().permute(0, 1, 3, 2, 4)  # [B, N, H, K, 2]
    gt = truth[:, :, :h, XY].double()  # [B, N, H, 2]
    centred = pts - pts.mean(-2, keepdim=True)
    cov = centred.transpose(-1, -2) @ centred / (k - 1)  # [B, N, H, 2, 2]
    d = 2
    factor = k ** (-1.0 / (d + 4))
    eye = torch.eye(d, dtype=cov.dtype, device=cov.device)
    bw = cov * factor**2 + KDE_COVARIANCE_JITTER * eye
    chol = torch.linalg.cholesky(bw)  # [B, N, H, 2, 2]
    diff = (gt[:, :, :, None, :] - pts).unsqueeze(-1)  # [B, N, H, K, 2, 1]
    sol = torch.linalg.solve_triangular(chol[:, :, :, None], diff, upper=False).squeeze(-1)  # [B, N, H, K, 2]
    maha = (sol**2).sum(-1)  # [B, N, H, K]
    log_det = 2 * torch.log(torch.diagonal(chol, dim1=-2, dim2=-1)).sum(-1)  # [B, N, H]
    log_kernel = -0.5 * maha - 0.5 * log_det[..., None] - 0.5 * d * math.log(2 * math.pi)
    log_pdf = torch.logsumexp(log_kernel, dim=-1) - math.log(k)  # [B, N, H]
    nll = -log_pdf.clamp(min=KDE_LOG_PDF_LOWER_BOUND)
    m = mask[:, :, :h]
    n_valid = m.sum(-1)
    valid = n_valid > 0
    value = torch.where(m, nll, torch.zeros_like(nll)).sum(-1) / n_valid.clamp(min=1)
    return MetricResult(value.to(samples.dtype), valid)


@dataclass(frozen=True)
class Footprint:
    """How ``cross_collision_rate`` approximates agent extents, in metres.

    A vehicle (a ``length`` x ``width`` rectangle centred on its position, aligned with its heading) is covered
    by ``circles`` equal discs on its axis, the standard multi-circle approximation: disc i sits at
    ``(-length / 2 + (2 i + 1) length / (2 n))`` along the heading with radius
    ``sqrt((length / (2 n)) ** 2 + (width / 2) ** 2)``, so the discs contain the rectangle (a slight
    over-estimate at the sides). Pedestrians, and any agent when samples carry no heading, are one disc; an
    agent of unknown size (NaN) takes the defaults of its kind.

    Attributes:
        pedestrian_radius: disc radius of a pedestrian (and cyclist).
        circles: discs per vehicle (>= 1).
        default_length, default_width: a vehicle's size when unknown.
    """

    pedestrian_radius: float = 0.2
    circles: int = 3
    default_length: float = 4.5
    default_width: float = 1.8

    def __post_init__(self) -> None:
        if self.pedestrian_radius <= 0 or self.default_length <= 0 or self.default_width <= 0:
            raise ValueError("Footprint sizes must be positive")
        if self.circles < 1:
            raise ValueError(f"Footprint.circles must be >= 1, got {self.circles}")


def _discs(samples: Tensor, length: Tensor, width: Tensor, kind: Tensor | None, fp: Footprint) -> tuple[Tensor, Tensor]:
    """Disc centres [B, N, K, T, C, 2] and radii [B, N, C] of every agent."""
    b, n = samples.shape[:2]
    c = fp.circles
    is_ped = torch.zeros(b, n, dtype=torch.bool, device=samples.device)
    if kind is not None:
        is_ped = kind.to(samples.device) != int(AgentKind.VEHICLE)
    ln = torch.where(torch.isnan(length), torch.full_like(length, fp.default_length), length).to(samples.dtype)
    wd = torch.where(torch.isnan(width), torch.full_like(width, fp.default_width), width).to(samples.dtype)
    idx = torch.arange(c, device=samples.device, dtype=samples.dtype)
    offset = -ln[..., None] / 2 + (2 * idx + 1) * ln[..., None] / (2 * c)  # [B, N, C]
    radius = torch.sqrt((ln / (2 * c)) ** 2 + (wd / 2) ** 2)[..., None].expand(b, n, c)
    single = is_ped if samples.shape[-1] > HEADING else torch.ones_like(is_ped)
    offset = torch.where(single[..., None], torch.zeros_like(offset), offset)
    radius = torch.where(single[..., None], torch.full_like(radius, fp.pedestrian_radius), radius)
    xy = samples[..., :2]  # [B, N, K, T, 2]
    if samples.shape[-1] > HEADING:
        heading = samples[..., HEADING]
        axis = torch.stack([torch.cos(heading), torch.sin(heading)], -1)  # [B, N, K, T, 2]
    else:
        axis = torch.zeros_like(xy)
    centres = xy[..., None, :] + offset[:, :, None, None, :, None] * axis[..., None, :]  # [B, N, K, T, C, 2]
    return centres, radius


def cross_collision_rate(
    samples: Tensor,
    agent_mask: Tensor,
    length: Tensor,
    width: Tensor,
    kind: Tensor | None = None,
    footprint: Footprint | None = None,
    step_mask: Tensor | None = None,
) -> MetricResult:
    """Whether two agents' predictions with the same sample index overlap at any step.

    Each unordered pair (i < j) of real agents of a scene, for each sample index k, counts once; it collides if
    at some step any disc of i overlaps any disc of j (centre distance < sum of radii, see ``Footprint``).

    Args:
        samples: [B, N, K, T, 2 or 3].
        agent_mask: [B, N] real agents.
        length, width: [B, N] metres (NaN: unknown).
        kind: [B, N] ``AgentKind`` codes (default: all vehicles).
        footprint: the disc approximation (default ``Footprint()``).
        step_mask: [B, N, T] optional; steps where either agent is masked are ignored.

    Returns:
        [B, K, N, N] 1.0 for a colliding pair, valid on the upper triangle of real pairs; ``.mean()`` is the
        share of colliding sample pairs.
    """
    fp = footprint or Footprint()
    b, n, k, t, _ = samples.shape
    centres, radius = _discs(samples, length, width, kind, fp)
    c = fp.circles
    pts = centres.permute(0, 2, 3, 1, 4, 5).reshape(b, k, t, n * c, 2)  # [B, K, T, N*C, 2]
    dist = torch.cdist(pts, pts).view(b, k, t, n, c, n, c)  # [B, K, T, N, C, N, C]
    reach = radius[:, :, :, None, None] + radius[:, None, None, :, :]  # [B, N, C, N, C]
    overlap = (dist < reach[:, None, None]).any(-1).any(-2)  # [B, K, T, N, N]
    if step_mask is not None:
        sm = step_mask.permute(0, 2, 1)  # [B, T, N]
        overlap = overlap & (sm[:, None, :, :, None] & sm[:, None, :, None, :])
    collided = overlap.any(2)  # [B, K, N, N]
    upper = torch.ones(n, n, dtype=torch.bool, device=samples.device).triu(1)
    pair = agent_mask[:, :, None] & agent_mask[:, None, :] & upper  # [B, N, N]
    valid = pair[:, None].expand(b, k, n, n)
    return MetricResult((collided & valid).to(samples.dtype), valid)


@dataclass(frozen=True)
class KinematicLimits:
    """Bounds a physically plausible predicted trajectory respects, with a relative tolerance.

    Finite differences of the predicted poses give per step the speed (chord length / dt), acceleration
    (difference of consecutive speeds / dt), yaw rate (wrapped heading difference / dt) and curvature (yaw rate
    / speed, only above ``min_speed_for_curvature`` where heading differences of tiny moves are noise). A step is
    feasible when each defined quantity is within ``limit * (1 + tolerance)``. Vehicle defaults contain the
    Social-WaGDAT bicycle decoder's own saturation bounds (``wagdat.config``: |a| <= 8 m/s^2 braking, 4 m/s^2
    accelerating; |steer| <= 0.6 rad with a wheelbase of 0.6 x the length, i.e. curvature tan(delta) / wheelbase
    <= 0.25 1/m for a 4.5 m car and <= 0.42 1/m down to a 2.7 m one at the default rear-axle reference point;
    sin(beta) / l_r, a little less, at the centre), so trajectories within those bounds come out at 100 %;
    the tolerance absorbs the finite differences. The yaw-rate bound (1 rad/s) is not one of the bicycle's: at
    max steering it is exceeded above ~4 m/s (lateral acceleration > 4 m/s^2), which counts as implausible.

    Attributes:
        max_speed: m/s.
        max_acceleration: |a| bound, m/s^2 (braking and accelerating).
        max_yaw_rate: rad/s.
        max_curvature: 1/m.
        min_speed_for_curvature: m/s.
        tolerance: relative slack on every bound.
    """

    max_speed: float = 50.0
    max_acceleration: float = 8.0
    max_yaw_rate: float = 1.0
    max_curvature: float = 0.4
    min_speed_for_curvature: float = 1.0
    tolerance: float = 0.1

    def __post_init__(self) -> None:
        for name in ("max_speed", "max_acceleration", "max_yaw_rate", "max_curvature"):
            if getattr(self, name) <= 0:
                raise ValueError(f"KinematicLimits.{name} must be positive, got {getattr(self, name)}")
        if self.min_speed_for_curvature < 0 or self.tolerance < 0:
            raise ValueError("KinematicLimits.min_speed_for_curvature and tolerance must be >= 0")

    @classmethod
    def for_kind(cls, kind: str) -> KinematicLimits:
        """Defaults for ``vehicle`` or ``pedestrian`` (people turn on the spot: no curvature bound to speak of)."""
        if kind == "vehicle":
            return cls()
        if kind == "pedestrian":
            return cls(max_speed=4.0, max_acceleration=4.0, max_yaw_rate=2 * math.pi, max_curvature=1e6)
        raise ValueError(f"unknown agent kind {kind!r} (expected vehicle or pedestrian)")


def kinematic_feasibility(
    samples: Tensor,
    dt: float,
    limits: KinematicLimits | None = None,
    agent_mask: Tensor | None = None,
    initial_pose: Tensor | None = None,
    initial_speed: Tensor | None = None,
) -> MetricResult:
    """Which predicted steps respect ``limits`` (see ``KinematicLimits`` for the finite differences).

    Args:
        samples: [B, N, K, T, 3] x, y, heading.
        dt: seconds between steps.
        limits: default ``KinematicLimits()`` (vehicles).
        agent_mask: [B, N] real agents (default: all).
        initial_pose: [B, N, 3] the pose at t0 (optional); with it the first step is scored too.
        initial_speed: [B, N] m/s at t0 (optional, needs ``initial_pose``); with it the first acceleration too.

    Returns:
        [B, N, K, T] 1.0 for a feasible step; a step is valid once its speed (and yaw rate) is defined, i.e.
        from step 1 (step 0 with ``initial_pose``); ``.mean()`` is the share of feasible steps.
    """
    lim = limits or KinematicLimits()
    if samples.dim() != 5 or samples.shape[-1] <= HEADING:
        raise ValueError(f"samples must be [B, N, K, T, 3] (x, y, heading), got {tuple(samples.shape)}")
    if dt <= 0:
        raise ValueError(f"dt must be positive, got {dt}")
    b, n, k, t, _ = samples.shape
    poses = samples[..., : HEADING + 1]
    if initial_pose is not None:
        start = initial_pose[:, :, None, None, : HEADING + 1].to(poses).expand(b, n, k, 1, HEADING + 1)
        poses = torch.cat([start, poses], dim=3)  # [B, N, K, T+1, 3]
    step = poses[..., 1:, :2] - poses[..., :-1, :2]
    speed = torch.linalg.vector_norm(step, dim=-1) / dt  # [B, N, K, S]
    dpsi = torch.remainder(poses[..., 1:, HEADING] - poses[..., :-1, HEADING] + math.pi, 2 * math.pi) - math.pi
    yaw_rate = dpsi / dt
    if initial_speed is not None and initial_pose is not None:
        v_prev = torch.cat([initial_speed[:, :, None, None].to(speed).expand(b, n, k, 1), speed[..., :-1]], -1)
        accel = (speed - v_prev) / dt
        accel_defined = torch.ones_like(speed, dtype=torch.bool)
    else:
        accel = torch.cat([torch.zeros_like(speed[..., :1]), speed[..., 1:] - speed[..., :-1]], -1) / dt
        accel_defined = torch.ones_like(speed, dtype=torch.bool)
        accel_defined[..., 0] = False
    slack = 1 + lim.tolerance
    curv_defined = speed > lim.min_speed_for_curvature
    curvature = yaw_rate.abs() / speed.clamp(min=1e-6)
    ok = (speed <= lim.max_speed * slack) & (yaw_rate.abs() <= lim.max_yaw_rate * slack)
    ok &= ~accel_defined | (accel.abs() <= lim.max_acceleration * slack)
    ok &= ~curv_defined | (curvature <= lim.max_curvature * slack)
    if initial_pose is None:  # step 0 has no predecessor: pad it as invalid
        ok = torch.cat([torch.zeros_like(ok[..., :1]), ok], -1)
    valid = torch.ones(b, n, k, t, dtype=torch.bool, device=samples.device)
    if initial_pose is None:
        valid[..., 0] = False
    if agent_mask is not None:
        valid &= agent_mask[:, :, None, None]
    return MetricResult((ok & valid).to(samples.dtype), valid)


# --- registry and aggregation -------------------------------------------------------------------------------


@dataclass(frozen=True)
class MetricInputs:
    """What the registry's metric functions read: one batch of predictions and its ground truth.

    Attributes:
        samples: [B, N, K, T, 3].
        truth: [B, N, >=T, >=2]; mask: [B, N, >=T]; agent_mask, length, width, kind: [B, N].
        dt: seconds between steps; kind_name: ``vehicle`` or ``pedestrian`` (picks kinematic limits).
        initial_pose: [B, N, 3] pose at t0 (optional; lets feasibility score the first step).
    """

    samples: Tensor
    truth: Tensor
    mask: Tensor
    agent_mask: Tensor
    length: Tensor
    width: Tensor
    kind: Tensor
    dt: float
    kind_name: str = "vehicle"
    initial_pose: Tensor | None = None


MetricFn = Callable[[MetricInputs, int | None], MetricResult]


def _feasibility(x: MetricInputs, h: int | None) -> MetricResult:
    s = x.samples if h is None else x.samples[:, :, :, :h]
    return kinematic_feasibility(s, x.dt, KinematicLimits.for_kind(x.kind_name), x.agent_mask, x.initial_pose)


def _collision(x: MetricInputs, h: int | None) -> MetricResult:
    s = x.samples if h is None else x.samples[:, :, :, :h]
    return cross_collision_rate(s, x.agent_mask, x.length, x.width, x.kind)


# name -> f(inputs, horizon_steps or None): every figure the evaluator reports, by one name.
METRICS: dict[str, MetricFn] = {
    "min_ade": lambda x, h: min_ade_fde(x.samples, x.truth, x.mask, h).result("min_ade"),
    "fde_of_best": lambda x, h: min_ade_fde(x.samples, x.truth, x.mask, h).result("fde_of_best"),
    "min_fde": lambda x, h: min_ade_fde(x.samples, x.truth, x.mask, h).result("min_fde"),
    "miss_rate": lambda x, h: miss_rate(x.samples, x.truth, x.mask, 2.0, h),
    "kde_nll": lambda x, h: kde_nll(x.samples, x.truth, x.mask, h),
    "cross_collision_rate": _collision,
    "kinematic_feasibility": _feasibility,
}


@dataclass
class MetricAccumulator:
    """Sums and counts of metrics over many batches, at several horizons.

    Keys are ``"{metric}@{steps}"`` (e.g. ``min_ade@20``) for each horizon in steps; ``None`` in ``horizons``
    means the full predicted length and gives the bare name.

    Attributes:
        metrics: names from ``METRICS`` (default: all; ``kde_nll`` is skipped automatically when K < 2).
        horizons: horizons in steps (``None``: the full length).
    """

    metrics: Sequence[str] = field(default_factory=lambda: tuple(METRICS))
    horizons: Sequence[int | None] = (None,)
    sums: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = [m for m in self.metrics if m not in METRICS]
        if unknown:
            raise ValueError(f"unknown metrics {unknown} (known: {', '.join(METRICS)})")

    @staticmethod
    def key(metric: str, horizon: int | None) -> str:
        return metric if horizon is None else f"{metric}@{horizon}"

    def update(self, inputs: MetricInputs) -> None:
        """Add one batch."""
        for h in self.horizons:
            for name in self.metrics:
                if name == "kde_nll" and inputs.samples.shape[2] < 2:
                    continue
                r = METRICS[name](inputs, h)
                key = self.key(name, h)
                self.sums[key] = self.sums.get(key, 0.0) + r.total()
                self.counts[key] = self.counts.get(key, 0) + r.count()

    def merge(self, other: MetricAccumulator) -> None:
        """Add another accumulator's sums and counts (e.g. from another process)."""
        for key, v in other.sums.items():
            self.sums[key] = self.sums.get(key, 0.0) + v
            self.counts[key] = self.counts.get(key, 0) + other.counts[key]

    def result(self) -> dict[str, float]:
        """Means over everything added (NaN where nothing counted)."""
        return {k: (self.sums[k] / self.counts[k] if self.counts[k] else math.nan) for k in self.sums}


def summarise(
    predictor,  # type: ignore[no-untyped-def]  # a wagdat.predictor.Predictor
    batches: Iterable,
    num_samples: int,
    *,
    metrics: Sequence[str] | None = None,
    horizons: Sequence[int | None] = (None,),
    mode: str = "sample",
    generator: torch.Generator | None = None,
    progress: bool = True,
) -> dict[str, float]:
    """Run ``predictor`` over ``batches`` (``SceneBatch`` with futures) and aggregate the metrics.

    Returns:
        ``MetricAccumulator.result()``, plus ``"agents"``: the number of scored agents.
    """
    acc = MetricAccumulator(metrics=tuple(metrics or METRICS), horizons=tuple(horizons))
    agents = 0
    info = predictor.info
    for batch in tqdm(batches, desc=f"evaluate {info.name}", disable=not progress, unit="batch"):
        with torch.inference_mode():
            samples = predictor.predict(batch.without_future(), num_samples, generator=generator, mode=mode)
        t = samples.shape[3]
        last = batch.history[:, :, -1]
        acc.update(
            MetricInputs(
                samples=samples,
                truth=batch.future[:, :, :t],
                mask=batch.future_mask[:, :, :t] & batch.agent_mask[:, :, None],
                agent_mask=batch.agent_mask,
                length=batch.length,
                width=batch.width,
                kind=batch.kind,
                dt=info.dt,
                kind_name=info.kind,
                initial_pose=last[..., : HEADING + 1],
            )
        )
        agents += int((batch.agent_mask & batch.future_mask[:, :, :t].any(-1)).sum())
    out = acc.result()
    out["agents"] = float(agents)
    return out
