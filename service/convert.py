"""JSON <-> ``SceneBatch`` and back: the only module of the service that builds or reads tensors.

How a request's agent becomes a row of the batch (``PredictorInfo`` gives ``dt`` and T_h = ``history_steps``):

- The most recent T_h points are kept, right-aligned so the last point is t0 (index T_h - 1); a shorter history
  leaves the earliest steps masked (``history_mask`` False, zeros).
- Speed is the backward difference ``|p_t - p_{t-1}| / dt``; one extra older point is read when the request has
  it, so every kept step has a backward difference except an agent's very first point, which takes the speed of
  the step after it (the forward difference).
- Heading is the request's third value, wrapped to [-pi, pi]; with ``[x, y]`` points it is the direction of the
  backward difference, held from the last step that moved at least ``MIN_DISPLACEMENT`` (a standing agent keeps
  the heading it arrived with), back-filled before the first such step, and 0 when the agent never moves.

The model runs in float32, whose step is 0.5 m at 5,000 km (UTM northings) and 1 m at 10,000 km: each scene's
positions are shifted, in float64, by a whole number of kilometres (``OFFSET_QUANTUM_M``: the mean of its agents'
last points, rounded), so the model sees coordinates within a few hundred metres of the origin and predicts as well
at 10,000 km as next to it (the model is translation invariant); its context map is shifted with it. Scenes within
500 m of the origin are not shifted at all.

Samples come back ``[B, N, K, T_f, 3]`` and leave, shifted back in float64, as one float64 array ``[K, T_f, 3]``
per agent in the request's frame, rounded to ``OUTPUT_DECIMALS`` decimals (10 micrometres; float32 inference is
not more precise than that at 100 m); the route serialises the arrays with orjson, which writes numpy arrays
natively (nested Python lists cost as much as the forward pass of the model: measured with py-spy on the 32-vehicle
benchmark request).
"""

from __future__ import annotations

import base64
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import torch
from torch import Tensor

from service.schemas import AgentHistory, SceneInput
from wagdat.data.batch import SceneBatch
from wagdat.layout import HEADING, SPEED, STATE_DIM, XY, AgentKind
from wagdat.predictor import PredictorInfo

# Below this displacement in one step (metres) the direction of motion is noise: the heading is held instead.
MIN_DISPLACEMENT = 0.01
OUTPUT_DECIMALS = 5
OFFSET_QUANTUM_M = 1000.0  # scenes are shifted by whole multiples of this (module docstring)
_KIND_CODES = {kind.name.lower(): int(kind) for kind in AgentKind}  # the schema's kind names -> int8 codes


@dataclass(frozen=True)
class ConvertedScenes:
    """A batch built from request scenes.

    Attributes:
        batch: the padded ``SceneBatch`` (no future).
        num_agents: [B] real agents per scene, in request order (rows ``0..num_agents[b]-1`` of scene ``b``).
        context_used: [B] whether scene ``b`` got context patches.
        offsets: [B, 2] float64 metres subtracted from scene ``b``'s x and y in ``batch`` (and added back to its
            samples).
    """

    batch: SceneBatch
    num_agents: list[int]
    context_used: list[bool]
    offsets: np.ndarray


def scenes_to_batch(
    scenes: Sequence[SceneInput],
    info: PredictorInfo,
    context_maps: Mapping[str, Any] | None = None,
    patch_spec: Any = None,
) -> ConvertedScenes:
    """Build the padded batch of ``scenes`` for a predictor described by ``info``.

    Args:
        scenes: validated request scenes (at least one, each with at least one agent of at least 2 points).
        info: the predictor's dt and history length.
        context_maps: network name -> ``ContextMap`` held by the predictor, or ``None``.
        patch_spec: the predictor's ``PatchSpec`` (needed to attach context).

    Returns:
        The batch (history ``[B, N, T_h, 4]``, masks ``[B, N, T_h]`` and ``[B, N]``) and per-scene facts.
    """
    t_h = info.history_steps
    window = t_h + 1  # one older point for the backward difference of the first kept step
    agents = [agent for scene in scenes for agent in scene.agents]
    num_agents = [len(scene.agents) for scene in scenes]
    a_total = len(agents)

    points, valid, has_heading = _recent_points(agents, window)

    xy = points[..., XY]  # [A, T_h+1, 2]
    step = xy[:, 1:] - xy[:, :-1]  # [A, T_h, 2]: displacement into step j+1
    step_valid = valid[:, 1:] & valid[:, :-1]  # [A, T_h]
    step_len = np.linalg.norm(step, axis=-1)  # [A, T_h]

    # Speed at every window step; the first valid point of each agent copies the next step's speed.
    speed = np.zeros((a_total, window))  # [A, T_h+1]
    speed[:, 1:] = np.where(step_valid, step_len / info.dt, 0.0)
    first = window - valid.sum(axis=1)  # [A] index of the first valid point (at most window - 2)
    rows = np.arange(a_total)
    speed[rows, first] = speed[rows, first + 1]

    # Heading from motion: direction of the backward difference where the agent moved, held / back-filled.
    moved = np.zeros((a_total, window), dtype=bool)  # [A, T_h+1]
    moved[:, 1:] = step_valid & (step_len >= MIN_DISPLACEMENT)
    motion_heading = np.zeros((a_total, window))  # [A, T_h+1]
    motion_heading[:, 1:] = np.arctan2(step[..., 1], step[..., 0])
    steps = np.arange(window)
    last_moved = np.maximum.accumulate(np.where(moved, steps, -1), axis=1)  # [A, T_h+1]
    first_moved = np.where(moved.any(axis=1), moved.argmax(axis=1), -1)  # [A]
    source = np.where(last_moved >= 0, last_moved, first_moved[:, None])  # [A, T_h+1]
    inferred = np.where(source >= 0, np.take_along_axis(motion_heading, np.maximum(source, 0), axis=1), 0.0)
    given = np.arctan2(np.sin(points[..., 2]), np.cos(points[..., 2]))  # wrapped to [-pi, pi]
    heading = np.where(has_heading[:, None], given, inferred)  # [A, T_h+1]

    b, n = len(scenes), max(num_agents)
    scene_of = np.repeat(np.arange(b), num_agents)  # [A]
    offsets = _scene_offsets(xy[:, -1], scene_of, b)  # [B, 2]

    state = np.zeros((a_total, t_h, STATE_DIM), dtype=np.float32)  # [A, T_h, 4]; drop the extra older point
    state[..., XY] = xy[:, 1:] - offsets[scene_of][:, None]  # in float64, then float32
    state[..., HEADING] = heading[:, 1:]
    state[..., SPEED] = speed[:, 1:]
    state_mask = valid[:, 1:]  # [A, T_h]
    state[~state_mask] = 0.0

    slot_of = np.concatenate([np.arange(c) for c in num_agents])  # [A]
    history = np.zeros((b, n, t_h, STATE_DIM), dtype=np.float32)  # [B, N, T_h, 4]
    history[scene_of, slot_of] = state
    history_mask = np.zeros((b, n, t_h), dtype=bool)  # [B, N, T_h]
    history_mask[scene_of, slot_of] = state_mask
    agent_mask = np.zeros((b, n), dtype=bool)  # [B, N]
    agent_mask[scene_of, slot_of] = True
    nan = math.nan
    length = np.full((b, n), nan, dtype=np.float32)  # [B, N] metres, NaN unknown
    length[scene_of, slot_of] = [nan if agent.length is None else agent.length for agent in agents]
    width = np.full((b, n), nan, dtype=np.float32)
    width[scene_of, slot_of] = [nan if agent.width is None else agent.width for agent in agents]
    kind = np.zeros((b, n), dtype=np.int8)  # [B, N] AgentKind codes (padding: vehicle, masked anyway)
    kind[scene_of, slot_of] = [_KIND_CODES[agent.kind] for agent in agents]

    batch = SceneBatch(
        history=torch.from_numpy(history),
        history_mask=torch.from_numpy(history_mask),
        agent_mask=torch.from_numpy(agent_mask),
        length=torch.from_numpy(length),
        width=torch.from_numpy(width),
        kind=torch.from_numpy(kind),
    )
    maps = dict(context_maps or {})
    can_attach = bool(maps) and patch_spec is not None
    networks = [scene.network if can_attach and scene.network in maps else None for scene in scenes]
    context_used = [net is not None for net in networks]
    if any(context_used):
        from wagdat.data.dataset import attach_context  # the data package; imported only when a map is used

        # One map per (network, offset), shifted as its scenes are: scenes of one network mostly share one.
        shifted: dict[str, Any] = {}
        keys: list[str | None] = []
        for net, (dx, dy) in zip(networks, offsets.tolist(), strict=True):
            if net is None:
                keys.append(None)
                continue
            key = f"{net} {dx:.0f} {dy:.0f}"
            if key not in shifted:
                cmap = maps[net]
                ox, oy = cmap.origin_xy
                shifted[key] = cmap if dx == dy == 0 else replace(cmap, origin_xy=(ox - dx, oy - dy))
            keys.append(key)
        batch = attach_context(batch, shifted, keys, patch_spec)
    return ConvertedScenes(batch=batch, num_agents=num_agents, context_used=context_used, offsets=offsets)


def _scene_offsets(last_xy: np.ndarray, scene_of: np.ndarray, scenes: int) -> np.ndarray:
    """[B, 2]: the mean of each scene's agents' last points ``last_xy`` [A, 2], rounded to ``OFFSET_QUANTUM_M``."""
    sums = np.zeros((scenes, 2))
    np.add.at(sums, scene_of, last_xy)
    mean = sums / np.bincount(scene_of, minlength=scenes)[:, None]
    return np.round(mean / OFFSET_QUANTUM_M) * OFFSET_QUANTUM_M


def _recent_points(agents: Sequence[AgentHistory], window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The last ``window`` points of every agent, right-aligned: ``[A, window, 3]`` (x, y, heading; heading 0
    for ``[x, y]`` points), which of them exist ``[A, window]``, and whether the agent gave headings ``[A]``."""
    a_total = len(agents)
    recent = [agent.history[-window:] for agent in agents]
    k, arity = len(recent[0]), len(recent[0][0])
    if all(len(r) == k and len(r[0]) == arity for r in recent):  # the common case: one array, no loop
        points = np.zeros((a_total, window, 3), dtype=np.float64)  # [A, T_h+1, (x, y, heading)]
        points[:, window - k :, :arity] = np.asarray(recent, dtype=np.float64)
        valid = np.zeros((a_total, window), dtype=bool)  # [A, T_h+1]
        valid[:, window - k :] = True
        return points, valid, np.full(a_total, arity == 3)
    points = np.zeros((a_total, window, 3), dtype=np.float64)
    valid = np.zeros((a_total, window), dtype=bool)
    has_heading = np.zeros(a_total, dtype=bool)  # [A]
    for a, points_a in enumerate(recent):
        one = np.asarray(points_a, dtype=np.float64)  # [k, 2 or 3]
        k, arity = one.shape
        points[a, window - k :, :arity] = one
        valid[a, window - k :] = True
        has_heading[a] = arity == 3
    return points, valid, has_heading


def samples_to_scenes(
    samples: Tensor, scenes: Sequence[SceneInput], converted: ConvertedScenes
) -> list[dict[str, Any]] | None:
    """Nest ``samples`` [B, N, K, T_f, 3] per scene and agent, in request order.

    Returns:
        One ``ScenePrediction``-shaped dict per scene (``samples``: a C-contiguous float64 array [K, T_f, 3] per
        agent), or ``None`` when a real agent's samples are not finite.
    """
    b = len(scenes)
    if samples.dim() != 5 or samples.shape[0] != b or samples.shape[-1] != 3:
        raise ValueError(f"predictor returned samples of shape {tuple(samples.shape)}, expected [{b}, N, K, T_f, 3]")
    # In numpy: a third of the time of the same steps in torch on this small array (0.11 against 0.27 ms after a
    # forward pass, the 32-vehicle benchmark request).
    real = samples.detach().cpu().numpy()[converted.batch.agent_mask.numpy()]  # [A, K, T_f, 3], a copy
    rounded = real.astype(np.float64)  # C-contiguous
    if not np.isfinite(rounded).all():
        return None
    if converted.offsets.any():  # back to the request's frame
        scene_of = np.repeat(np.arange(b), converted.num_agents)  # [A]
        rounded[..., :2] += converted.offsets[scene_of][:, None, None]
    np.round(rounded, OUTPUT_DECIMALS, out=rounded)
    out: list[dict[str, Any]] = []
    offset = 0
    for scene, count, used in zip(scenes, converted.num_agents, converted.context_used, strict=True):
        agents = [{"agent_id": agent.agent_id, "samples": rounded[offset + i]} for i, agent in enumerate(scene.agents)]
        offset += count
        out.append({"scene_id": scene.scene_id, "context_used": used, "agents": agents})
    return out


def encode_base64(scenes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``samples_to_scenes``'s scenes with each scene's samples packed into ``samples_base64``.

    The string holds the little-endian float32 array ``[agents, K, T_f, 3]`` of the scene, agents in order; the
    agents keep only their ``agent_id``.
    """
    out = []
    for scene in scenes:
        agents = scene["agents"]  # at least one (the schema's minimum)
        packed = np.stack([a["samples"] for a in agents]).astype("<f4")
        out.append(
            {
                "scene_id": scene["scene_id"],
                "context_used": scene["context_used"],
                "agents": [{"agent_id": a["agent_id"]} for a in agents],
                "samples_base64": base64.b64encode(packed.tobytes()).decode("ascii"),
            }
        )
    return out


def warmup_scene() -> SceneInput:
    """Two agents of three points: the smallest input that runs every code path of a predictor."""
    return SceneInput.model_validate(
        {
            "scene_id": "warmup",
            "agents": [
                {"agent_id": "a", "kind": "vehicle", "history": [[0.0, 0.0], [1.0, 0.0], [2.0, 0.1]]},
                {"agent_id": "b", "kind": "vehicle", "history": [[5.0, 5.0, -math.pi / 2], [5.0, 4.0, -math.pi / 2]]},
            ],
        }
    )
