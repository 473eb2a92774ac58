"""Feature extractor: State MLP, Relation MLP and Context CNN, with the agent-frame transforms they read.

Every feature is expressed in an agent's own frame, so the model is translation and rotation invariant:

- state features of agent i: its states relative to its pose at t0 (origin = last observed position, x axis =
  last observed heading);
- relation features of the ordered pair (i, j) at step t: j's state relative to i's pose **at step t** (so
  e_ij != e_ji);
- context patches are agent-centred and heading-aligned already (``wagdat.data``).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from wagdat.layout import HEADING, SPEED, XY

STATE_FEATURES = 6  # x, y, vx, vy, cos(heading), sin(heading), all in the agent's t0 frame
RELATION_FEATURES = {"cartesian": 6, "polar": 7}


def rotate(xy: Tensor, angle: Tensor) -> Tensor:
    """Rotate vectors counter-clockwise by ``angle``: ``xy [..., 2]``, ``angle [...]`` radians."""
    c, s = torch.cos(angle), torch.sin(angle)
    x, y = xy[..., 0], xy[..., 1]
    return torch.stack([c * x - s * y, s * x + c * y], dim=-1)


def mlp(in_dim: int, hidden: int, out_dim: int, layers: int, negative_slope: float = 0.2) -> nn.Sequential:
    """``layers`` linear layers with LeakyReLU between them (none after the last)."""
    dims = [in_dim] + [hidden] * (layers - 1) + [out_dim]
    mods: list[nn.Module] = []
    for k in range(layers):
        mods.append(nn.Linear(dims[k], dims[k + 1]))
        if k < layers - 1:
            mods.append(nn.LeakyReLU(negative_slope))
    return nn.Sequential(*mods)


def agent_frame_states(states: Tensor, mask: Tensor, origin: Tensor, yaw: Tensor, pos_scale: float, speed_scale: float):
    """State features in each agent's t0 frame.

    Args:
        states: [B, N, T, 4] world states (``layout.STATE_FIELDS``).
        mask: [B, N, T] valid steps.
        origin: [B, N, 2] the agent's position at t0 (world, metres).
        yaw: [B, N] its heading at t0 (radians).
        pos_scale, speed_scale: metres and m/s mapped to 1.0.

    Returns:
        [B, N, T, 6] (x, y, vx, vy, cos h, sin h) scaled, zeros where masked.
    """
    rel_xy = rotate(states[..., XY] - origin[:, :, None], -yaw[:, :, None]) / pos_scale  # [B, N, T, 2]
    rel_h = states[..., HEADING] - yaw[:, :, None]  # [B, N, T]
    c, s = torch.cos(rel_h), torch.sin(rel_h)
    v = states[..., SPEED] / speed_scale
    feats = torch.cat([rel_xy, (v * c)[..., None], (v * s)[..., None], c[..., None], s[..., None]], dim=-1)
    return torch.where(mask[..., None], feats, torch.zeros_like(feats))


def pair_relations(state_i: Tensor, state_j: Tensor, coords: str, pos_scale: float, speed_scale: float) -> Tensor:
    """Relative state of ordered pairs (i, j): j seen from i's pose at the same step.

    Args:
        state_i, state_j: [..., 4] world states of the two ends (``layout.STATE_FIELDS``), broadcastable.
        coords: ``"cartesian"`` (dx, dy in i's frame) or ``"polar"`` (distance, cos and sin of the bearing).
        pos_scale, speed_scale: metres and m/s mapped to 1.0.

    Returns:
        [..., F] with F = ``RELATION_FEATURES[coords]``: relative position, cos/sin of the relative heading,
        relative velocity in i's frame. Not symmetric: (i, j) and (j, i) differ.
    """
    h_i, h_j = state_i[..., HEADING], state_j[..., HEADING]
    v_i, v_j = state_i[..., SPEED], state_j[..., SPEED]
    d_xy = rotate(state_j[..., XY] - state_i[..., XY], -h_i) / pos_scale  # [..., 2]
    # j's velocity in i's frame minus i's own velocity (speed along i's x axis).
    d_h = h_j - h_i
    c, s = torch.cos(d_h), torch.sin(d_h)
    d_vel = torch.stack([v_j * c - v_i, v_j * s], dim=-1) / speed_scale  # [..., 2]
    if coords == "polar":
        # The self pair has distance 0, where the bearing is undefined: an epsilon keeps it finite (no gradient
        # flows here anyway, the states are data).
        dist = torch.sqrt((d_xy**2).sum(-1, keepdim=True) + 1e-12)
        pos = torch.cat([dist, d_xy / dist.clamp_min(1e-6)], dim=-1)
    else:
        pos = d_xy
    return torch.cat([pos, c[..., None], s[..., None], d_vel], dim=-1)


class StateMLP(nn.Module):
    """Per-agent, per-step state encoder.

    Shapes:
        input [..., 6] (``agent_frame_states``) -> output [..., out_dim].
    """

    def __init__(self, hidden: int = 64, out_dim: int = 64, layers: int = 3, negative_slope: float = 0.2) -> None:
        super().__init__()
        self.hidden, self.out_dim = hidden, out_dim
        self.net = mlp(STATE_FEATURES, hidden, out_dim, layers, negative_slope)

    def forward(self, x: Tensor) -> Tensor:
        return self.net(x)


class RelationMLP(nn.Module):
    """Edge encoder of an ordered pair's relative state (run on the valid edges only).

    Shapes:
        input [E, F] (rows of ``pair_relations``) -> output [E, edge_dim].
    """

    def __init__(
        self, coords: str = "cartesian", hidden: int = 64, edge_dim: int = 16, layers: int = 3, negative_slope=0.2
    ) -> None:
        super().__init__()
        self.coords, self.edge_dim = coords, edge_dim
        self.net = mlp(RELATION_FEATURES[coords], hidden, edge_dim, layers, negative_slope)

    def forward(self, x: Tensor) -> Tensor:
        return self.net(x)


# The largest conv layer (input size x output size) run as one dense matrix product (below): 1 MiB of float32.
DENSE_CONV_MAX = 1 << 18


def conv_as_matrix_index(c_in: int, c_out: int, side_in: int, kernel: int, stride: int, padding: int) -> Tensor:
    """Where each entry of a conv layer's dense matrix comes from in its weight.

    A conv layer on a small input is a linear map from ``c_in * side_in^2`` to ``c_out * side_out^2`` values (both
    flattened channel-major, as ``flatten(1)`` lays out [C, S, S]). Entry (input (ci, hi, wi), output (co, ho, wo))
    is ``weight[co, ci, hi - ho * stride + padding, wi - wo * stride + padding]`` where that tap lies inside the
    kernel, else 0.

    Returns:
        [c_in * side_in^2, c_out * side_out^2] indices into ``weight.flatten()`` with one zero appended (the index
        ``weight.numel()`` stands for the zero).
    """
    side_out = (side_in + 2 * padding - kernel) // stride + 1
    pos_in, pos_out = torch.arange(side_in), torch.arange(side_out)
    tap = pos_in[:, None] - pos_out[None, :] * stride + padding  # [side_in, side_out]
    inside = (tap >= 0) & (tap < kernel)
    tap = tap.clamp(0, kernel - 1)
    ci = torch.arange(c_in).view(c_in, 1, 1, 1, 1, 1)
    co = torch.arange(c_out).view(1, 1, 1, c_out, 1, 1)
    kh, kw = tap.view(1, side_in, 1, 1, side_out, 1), tap.view(1, 1, side_in, 1, 1, side_out)
    idx = ((co * c_in + ci) * kernel + kh) * kernel + kw
    valid = inside.view(1, side_in, 1, 1, side_out, 1) & inside.view(1, 1, side_in, 1, 1, side_out)
    zero = c_out * c_in * kernel * kernel
    return torch.where(valid, idx, torch.full_like(idx, zero)).reshape(c_in * side_in**2, c_out * side_out**2)


class ContextCNN(nn.Module):
    """Context encoder: conv layers (zero padding, LeakyReLU) over a (density, vx, vy) patch, then a linear map.

    Run it once over all valid (agent, step) patches gathered into one tensor; padding never reaches it.

    The trailing layers, whose inputs are a few cells wide (layers 2-5 with the defaults: 8 x 8 cells and less),
    run as one dense matrix product each (``conv_as_matrix_index``): the same linear map as the convolution, with
    the weights gathered into the matrix on every call (so they train as conv weights and the state dict is
    unchanged), and several times faster on the CPU than the convolution's backward pass on such small inputs.

    Shapes:
        input [M, 3, P, P] -> output [M, out_dim].
    """

    def __init__(
        self,
        patch_size: int = 16,
        channels: tuple[int, ...] = (8, 16, 16, 16, 16),
        strides: tuple[int, ...] = (2, 2, 2, 1, 1),
        kernel: int = 5,
        out_dim: int = 32,
        negative_slope: float = 0.2,
        in_channels: int = 3,
    ) -> None:
        super().__init__()
        self.patch_size, self.out_dim = patch_size, out_dim
        mods: list[nn.Module] = []
        shapes: list[tuple[int, int, int, int]] = []  # (c_in, c_out, side_in, stride)
        c_in, side = in_channels, patch_size
        for c_out, stride in zip(channels, strides, strict=True):
            mods += [nn.Conv2d(c_in, c_out, kernel, stride=stride, padding=kernel // 2), nn.LeakyReLU(negative_slope)]
            shapes.append((c_in, c_out, side, stride))
            c_in, side = c_out, (side + 2 * (kernel // 2) - kernel) // stride + 1
        self.convs = nn.Sequential(*mods)
        self.head = nn.Linear(c_in * side * side, out_dim)
        # Dense layers form a suffix: the tensor is flattened once, before the first of them.
        self.first_dense = len(shapes)
        for k in range(len(shapes) - 1, -1, -1):
            ci, co, s_in, st = shapes[k]
            s_out = (s_in + 2 * (kernel // 2) - kernel) // st + 1
            if ci * s_in * s_in * co * s_out * s_out > DENSE_CONV_MAX:
                break
            self.first_dense = k
        for k in range(self.first_dense, len(shapes)):
            ci, co, s_in, st = shapes[k]
            index = conv_as_matrix_index(ci, co, s_in, kernel, st, kernel // 2)
            self.register_buffer(f"dense_index_{k}", index, persistent=False)

    def forward(self, patches: Tensor) -> Tensor:
        h = patches
        for k in range(len(self.convs) // 2):
            conv, act = self.convs[2 * k], self.convs[2 * k + 1]
            if k < self.first_dense:
                h = act(conv(h))  # [M, C, S, S]
                continue
            if k == self.first_dense:
                h = h.flatten(1)
            index: Tensor = getattr(self, f"dense_index_{k}")
            matrix = torch.cat([conv.weight.reshape(-1), conv.weight.new_zeros(1)])[index]  # [in, out]
            bias = conv.bias.repeat_interleave(index.shape[1] // conv.bias.shape[0])
            h = act(torch.addmm(bias, h, matrix))  # [M, C * S * S], channel-major like flatten(1)
        return self.head(h.flatten(1))  # [M, out_dim]

    def __repr__(self) -> str:
        return f"{type(self).__name__}(patch={self.patch_size}, out={self.out_dim}, convs={len(self.convs) // 2})"


class FeatureExtractor(nn.Module):
    """Node and edge attributes of one graph sequence (history or future), shared by both graphs.

    Node attributes: State MLP || Context CNN (or the learned "no context" embedding where a patch is missing or
    the scene has no map), projected to ``node_dim``; without context (variant ``T``) the State MLP output.
    Edge attributes: the Relation MLP of each ordered pair within ``edge_threshold_m`` at the same step,
    computed on the valid edges only. Only ``|e_ij|^2`` reaches the attention, so that is what is returned.

    Args:
        config: ``ModelConfig.features``.
        node_dim: node attribute size.
        edge_threshold_m: metres.
        use_context: build the Context CNN.
        patch_size: P.
        negative_slope: LeakyReLU slope.
        use_edges: build the Relation MLP (``False`` for the equal-coefficient ablation: ``edge_sq`` is 0).
    """

    def __init__(
        self,
        config,  # FeatureConfig; untyped here to keep wagdat.nn free of wagdat.config imports at type level
        node_dim: int,
        edge_threshold_m: float,
        use_context: bool,
        patch_size: int = 16,
        negative_slope: float = 0.2,
        use_edges: bool = True,
    ) -> None:
        super().__init__()
        self.config, self.node_dim, self.use_context = config, node_dim, use_context
        self.edge_threshold_m = edge_threshold_m
        self.state_mlp = StateMLP(config.state_hidden, config.state_hidden, config.state_layers, negative_slope)
        # The equal-coefficient ablation never reads edge attributes: no Relation MLP (no unused parameters).
        self.relation_mlp: RelationMLP | None = (
            RelationMLP(
                config.relation_coords, config.relation_hidden, config.edge_dim, config.relation_layers, negative_slope
            )
            if use_edges
            else None
        )
        if use_context:
            self.context_cnn: ContextCNN | None = ContextCNN(
                patch_size,
                config.context_channels,
                config.context_strides,
                config.context_kernel,
                config.context_dim,
                negative_slope,
            )
            self.no_context = nn.Parameter(torch.zeros(config.context_dim))
            self.node_proj = nn.Linear(config.state_hidden + config.context_dim, node_dim)
        else:
            self.context_cnn = None
            self.node_proj = nn.Linear(config.state_hidden, node_dim)

    def nodes(
        self,
        states: Tensor,
        mask: Tensor,
        origin: Tensor,
        yaw: Tensor,
        patches: Tensor | None,
        context_valid: Tensor | None,
    ) -> Tensor:
        """Node attributes.

        Args:
            states: [B, N, T, 4] world states (zeros where masked).
            mask: [B, N, T].
            origin: [B, N, 2], yaw: [B, N]: each agent's t0 pose.
            patches: [B, N, T, 3, P, P] or None.
            context_valid: [B] or None (all valid when patches are given).

        Returns:
            [B, N, T, node_dim], zeros where masked.
        """
        b, n, t, _ = states.shape
        cfg = self.config
        with torch.profiler.record_function("state_mlp"):
            feats = self.state_mlp(
                agent_frame_states(states, mask, origin, yaw, cfg.position_scale_m, cfg.speed_scale_mps)
            )
        if self.context_cnn is not None:
            ctx = self.no_context.expand(b, n, t, -1)  # [B, N, T, C]
            if patches is not None:
                valid = mask if context_valid is None else mask & context_valid[:, None, None]
                # Run even on zero valid patches (an empty batch) so every parameter takes part in each step's
                # graph (DistributedDataParallel expects it).
                with torch.profiler.record_function("context_cnn"):
                    encoded = self.context_cnn(patches[valid])  # [M, C]: valid patches only, no padding
                scattered = ctx.new_zeros(b, n, t, ctx.shape[-1]).index_put((valid,), encoded)
                ctx = torch.where(valid[..., None], scattered, ctx)
            feats = torch.cat([feats, ctx], dim=-1)
        out = self.node_proj(feats)
        return torch.where(mask[..., None], out, torch.zeros_like(out))

    def edges(self, states: Tensor, mask: Tensor) -> tuple[Tensor, Tensor]:
        """Adjacency and squared edge-attribute norms of each step's graph.

        Args:
            states: [B, N, T, 4] world states (zeros where masked).
            mask: [B, N, T].

        Returns:
            ``edge_sq [B*T, N, N]`` (``|e_ij|^2``, 0 where no edge) and ``adjacency [B*T, N, N]`` bool: both ends
            valid and within the threshold, plus the self loop of every valid node.
        """
        b, n, t, _ = states.shape
        cfg = self.config
        states_t = states.transpose(1, 2).reshape(b * t, n, -1)  # [B*T, N, 4]
        mask_t = mask.transpose(1, 2).reshape(b * t, n)  # [B*T, N]
        xy = states_t[..., XY]
        close = ((xy[:, None, :, :] - xy[:, :, None, :]) ** 2).sum(-1) <= self.edge_threshold_m**2  # [B*T, N, N]
        adjacency = mask_t[:, :, None] & mask_t[:, None, :] & close
        eye = torch.eye(n, dtype=torch.bool, device=states.device)
        adjacency = adjacency | (eye & mask_t[:, :, None])
        if self.relation_mlp is None:
            return states.new_zeros(b * t, n, n), adjacency
        with torch.profiler.record_function("relation_mlp"):
            g_idx, i_idx, j_idx = adjacency.nonzero(as_tuple=True)  # the E valid edges
            rel = pair_relations(
                states_t[g_idx, i_idx],
                states_t[g_idx, j_idx],
                cfg.relation_coords,
                cfg.position_scale_m,
                cfg.speed_scale_mps,
            )  # [E, F]
            e = self.relation_mlp(rel)  # [E, edge_dim]: valid edges only
            edge_sq = states.new_zeros(b * t, n, n).index_put((g_idx, i_idx, j_idx), (e * e).sum(-1))
        return edge_sq, adjacency
