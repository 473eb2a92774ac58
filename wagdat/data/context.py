"""Context maps: an occupancy density map and a mean velocity field, and agent-centred patches of them.

As in the Social-WaGDAT supplement: the world is binned at ``resolution`` metres (1 m); the density is the count
of track rows per bin divided by the largest count (so in [0, 1]); the velocity field is the mean world-frame
(vx, vy) in m/s of the rows in each bin, 0 where a bin has no rows. Built from the **training split only**.

Grid convention: ``density[i, j]`` is the cell with x in ``[ox + j r, ox + (j+1) r)`` and y in
``[oy + i r, oy + (i+1) r)``, where ``(ox, oy) = origin_xy`` is the world position of the lower-left corner of
cell ``[0, 0]`` and ``r = resolution``. Rows go with +y, columns with +x.

Patch convention (``sample_patches``): ``patch[..., c, u, v]`` samples the map at the point

    p = centre + (u - (P-1)/2) * s * f + (v - (P-1)/2) * s * l,   centre = xy + forward_offset * f,

where ``f = (cos h, sin h)`` is the agent's forward axis, ``l = (-sin h, cos h)`` its left axis, ``s`` the patch
resolution and ``P`` the patch size: **rows (u) run forward, columns (v) run to the agent's left**. Channels are
(density, vx', vy') with the velocity rotated into the agent's frame (vx' along forward, vy' along left).
Sampling is bilinear between cell centres with zeros outside the map (``grid_sample``, ``align_corners=False``).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor

from wagdat.data.files import input_file, open_npz
from wagdat.errors import UserError
from wagdat.io import atomic_savez

CONTEXT_FORMAT_VERSION = 1
CONTEXT_CHANNELS = ("density", "vx", "vy")
MAX_CELLS = 50_000_000  # 600 MB of float32 maps: larger means wrong units (e.g. centimetres), not a big network


@dataclass(frozen=True)
class PatchSpec:
    """Agent-centred patches.

    Attributes:
        size: P, cells per side.
        resolution: metres per patch cell.
        forward_offset: metres the patch centre lies ahead of the agent along its heading (the future matters
            more than the past).
    """

    size: int = 16
    resolution: float = 1.0
    forward_offset: float = 4.0

    def __post_init__(self) -> None:
        if self.size < 1:
            raise ValueError(f"patch size must be >= 1 cell, got {self.size}")
        if not self.resolution > 0:
            raise ValueError(f"patch resolution must be positive metres, got {self.resolution}")
        if not math.isfinite(self.forward_offset):
            raise ValueError(f"forward_offset must be finite metres, got {self.forward_offset}")

    def to_dict(self) -> dict[str, Any]:
        return {"size": self.size, "resolution": self.resolution, "forward_offset": self.forward_offset}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PatchSpec:
        return cls(**d)


@dataclass(frozen=True)
class ContextMap:
    """One network's (or scene's) density map and velocity field.

    Attributes:
        density: [H, W] float32 in [0, 1].
        velocity: [2, H, W] float32 world-frame (vx, vy) m/s, 0 where no data.
        origin_xy: world (x, y) metres of the lower-left corner of cell [0, 0].
        resolution: metres per cell.
        name: the network or scene name (``Tracks.source``).
    """

    density: Tensor
    velocity: Tensor
    origin_xy: tuple[float, float]
    resolution: float = 1.0
    name: str = ""

    def __post_init__(self) -> None:
        if self.density.dim() != 2:
            raise ValueError(f"density must be [H, W], got {tuple(self.density.shape)}")
        if tuple(self.velocity.shape) != (2, *self.density.shape):
            raise ValueError(
                f"velocity must be [2, {', '.join(map(str, self.density.shape))}], got {tuple(self.velocity.shape)}"
            )
        if not self.resolution > 0:
            raise ValueError(f"resolution must be positive metres, got {self.resolution}")
        if len(self.origin_xy) != 2:
            raise ValueError(f"origin_xy must be (x, y), got {self.origin_xy}")

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.density.shape[0]), int(self.density.shape[1])

    @property
    def stacked(self) -> Tensor:
        """[3, H, W]: density, vx, vy."""
        return torch.cat([self.density[None], self.velocity], dim=0)

    @classmethod
    def build(
        cls,
        xs: np.ndarray,
        ys: np.ndarray,
        vxs: np.ndarray,
        vys: np.ndarray,
        resolution: float = 1.0,
        name: str = "",
        margin: int = 0,
        bounds: tuple[float, float, float, float] | None = None,
    ) -> ContextMap:
        """Bin positions [M] and world velocities [M] (m/s) into a map.

        Args:
            xs, ys: [M] positions, metres. Non-finite rows are ignored.
            vxs, vys: [M] world-frame velocity components, m/s.
            resolution: metres per cell.
            name: the map's name.
            margin: empty cells added around the data's bounding box.
            bounds: ``(xmin, ymin, xmax, ymax)`` to use instead of the data's bounding box (rows outside ignored).

        Returns:
            The map; the origin is a multiple of ``resolution`` (cells line up across maps of one network).
        """
        if not resolution > 0:
            raise ValueError(f"resolution must be positive metres, got {resolution}")
        xs, ys = np.asarray(xs, np.float64), np.asarray(ys, np.float64)
        vxs, vys = np.asarray(vxs, np.float64), np.asarray(vys, np.float64)
        ok = np.isfinite(xs) & np.isfinite(ys) & np.isfinite(vxs) & np.isfinite(vys)
        xs, ys, vxs, vys = xs[ok], ys[ok], vxs[ok], vys[ok]
        if bounds is None:
            if len(xs) == 0:
                raise ValueError(f"context map {name!r}: no rows to build from")
            bounds = (xs.min(), ys.min(), xs.max(), ys.max())
        x0 = (math.floor(bounds[0] / resolution) - margin) * resolution
        y0 = (math.floor(bounds[1] / resolution) - margin) * resolution
        w = math.floor((bounds[2] - x0) / resolution) + 1 + margin
        h = math.floor((bounds[3] - y0) / resolution) + 1 + margin
        if h * w > MAX_CELLS:
            raise UserError(f"context map {name!r}: {h} x {w} cells at {resolution} m is too large (check units)")
        j = np.floor((xs - x0) / resolution).astype(np.int64)
        i = np.floor((ys - y0) / resolution).astype(np.int64)
        inside = (i >= 0) & (i < h) & (j >= 0) & (j < w)
        flat = i[inside] * w + j[inside]
        counts = np.bincount(flat, minlength=h * w).astype(np.float64)
        sum_vx = np.bincount(flat, weights=vxs[inside], minlength=h * w)
        sum_vy = np.bincount(flat, weights=vys[inside], minlength=h * w)
        has = counts > 0
        mean_vx = np.divide(sum_vx, counts, out=np.zeros_like(sum_vx), where=has)
        mean_vy = np.divide(sum_vy, counts, out=np.zeros_like(sum_vy), where=has)
        peak = counts.max() if len(counts) else 0.0
        density = counts / peak if peak > 0 else counts
        return cls(
            density=torch.from_numpy(density.reshape(h, w).astype(np.float32)),
            velocity=torch.from_numpy(np.stack([mean_vx, mean_vy]).reshape(2, h, w).astype(np.float32)),
            origin_xy=(float(x0), float(y0)),
            resolution=float(resolution),
            name=name,
        )

    @classmethod
    def from_states(
        cls, x: np.ndarray, y: np.ndarray, heading: np.ndarray, speed: np.ndarray, **kwargs: Any
    ) -> ContextMap:
        """``build`` from state rows (heading radians, speed m/s): v = speed * (cos h, sin h)."""
        return cls.build(x, y, speed * np.cos(heading), speed * np.sin(heading), **kwargs)

    def to_state(self, half: bool = False) -> dict[str, Any]:
        """A dict of tensors and plain values that ``torch.load(..., weights_only=True)`` reads back.

        With ``half`` the grids are stored as float16 (``from_state`` reads them back as float32): half the
        bytes, at a rounding of at most 2.4e-4 on the density (in [0, 1]) and 0.016 m/s on a 43 m/s velocity
        (float16 keeps 11 significant bits).
        """
        dtype = torch.float16 if half else self.density.dtype
        return {
            "format_version": CONTEXT_FORMAT_VERSION,
            "density": self.density.to(dtype).contiguous(),
            "velocity": self.velocity.to(dtype).contiguous(),
            "origin_xy": [float(self.origin_xy[0]), float(self.origin_xy[1])],
            "resolution": float(self.resolution),
            "name": str(self.name),
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> ContextMap:
        if state.get("format_version") != CONTEXT_FORMAT_VERSION:
            raise UserError(
                f"context map state has format version {state.get('format_version')}, expected {CONTEXT_FORMAT_VERSION}"
            )
        return cls(
            density=state["density"].float(),
            velocity=state["velocity"].float(),
            origin_xy=(float(state["origin_xy"][0]), float(state["origin_xy"][1])),
            resolution=float(state["resolution"]),
            name=str(state["name"]),
        )

    def save(self, path: str | os.PathLike) -> None:
        """Write the map to ``path`` (.npz) atomically."""
        header = {
            "format_version": CONTEXT_FORMAT_VERSION,
            "origin_xy": list(self.origin_xy),
            "resolution": self.resolution,
            "name": self.name,
            "channels": list(CONTEXT_CHANNELS),
        }
        atomic_savez(
            path,
            {
                "density": self.density.numpy(),
                "velocity": self.velocity.numpy(),
                "header": np.array(json.dumps(header)),
            },
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> ContextMap:
        """Read a map written by ``save``; a ``UserError`` names the file when it is missing or malformed."""
        path = input_file(path, "context map file")
        try:
            with open_npz(path) as z:
                header = json.loads(str(z["header"]))
                if header.get("format_version") != CONTEXT_FORMAT_VERSION:
                    raise UserError(
                        f"{path}: context map format version {header.get('format_version')}, "
                        f"expected {CONTEXT_FORMAT_VERSION}"
                    )
                return cls(
                    density=torch.from_numpy(np.array(z["density"], np.float32)),
                    velocity=torch.from_numpy(np.array(z["velocity"], np.float32)),
                    origin_xy=(float(header["origin_xy"][0]), float(header["origin_xy"][1])),
                    resolution=float(header["resolution"]),
                    name=str(header["name"]),
                )
        except UserError:
            raise
        except (OSError, KeyError, ValueError, TypeError, json.JSONDecodeError) as exc:
            raise UserError(f"{path}: not a wagdat context map ({type(exc).__name__}: {exc})") from exc


def patch_offsets(spec: PatchSpec) -> Tensor:
    """[P, P, 2] (forward, left) metres of each patch cell centre from the patch centre."""
    p = spec.size
    ticks = (torch.arange(p, dtype=torch.float32) - (p - 1) / 2) * spec.resolution
    fwd, left = torch.meshgrid(ticks, ticks, indexing="ij")  # rows forward, columns left
    return torch.stack([fwd, left], dim=-1)


def _affine_grid(theta: Tensor, p: int) -> Tensor:
    """``F.affine_grid(theta, [M, 1, P, P], align_corners=False)`` by broadcasting: ``theta [M, 2, 3]`` ->
    ``[M, P, P, 2]``. The same values (to float rounding) in about a fifth of its time on the CPU, where
    ``affine_grid`` multiplies a materialised base grid by every ``theta`` (measured: a third of a training batch's
    collation)."""
    ticks = (torch.arange(p, dtype=theta.dtype, device=theta.device) * 2 + 1) / p - 1  # cell centres in [-1, 1]
    coords = []
    for row in (0, 1):
        along_cols = theta[:, row, 0, None] * ticks  # [M, P] (output x: the column index)
        along_rows = torch.addcmul(theta[:, row, 2, None], theta[:, row, 1, None], ticks)  # [M, P] (output y)
        coords.append(along_rows[:, :, None] + along_cols[:, None, :])  # [M, P, P]
    return torch.stack(coords, dim=-1)


def sample_patches(cmap: ContextMap, xy: Tensor, heading: Tensor, spec: PatchSpec) -> Tensor:
    """Agent-centred, heading-aligned patches of one map, for any number of agents and steps in one call.

    Args:
        cmap: the map.
        xy: [..., 2] agent positions, world metres.
        heading: [...] radians counter-clockwise from +x.
        spec: the patch geometry.

    Returns:
        [..., 3, P, P] float32: (density, vx', vy') with the velocity in the agent's frame; rows run forward,
        columns to the agent's left (module docstring). Zeros outside the map.
    """
    if xy.shape[-1] != 2 or xy.shape[:-1] != heading.shape:
        raise ValueError(f"xy must be [..., 2] and heading [...], got {tuple(xy.shape)} and {tuple(heading.shape)}")
    lead = heading.shape
    p = spec.size
    h = heading.reshape(-1).float()  # [M]
    xy_f = xy.reshape(-1, 2).float()  # [M, 2]
    m = h.shape[0]
    if m == 0:
        return torch.zeros(*lead, 3, p, p)
    cos, sin = torch.cos(h), torch.sin(h)  # [M]
    centre = xy_f + spec.forward_offset * torch.stack([cos, sin], dim=-1)  # [M, 2] world metres
    hh, ww = cmap.shape
    ox, oy = cmap.origin_xy
    # One affine map per agent from the patch's normalised output coordinates to the map's (grid_sample,
    # align_corners=False: -1 and 1 are the outer edges). affine_grid's output x runs along patch columns (left)
    # and y along patch rows (forward); both span half = P s / 2 metres:
    #   world = centre + (y_out * half) f + (x_out * half) l,  grid = k * (world - origin) - 1,  k = 2 / (r W or H).
    half = p * spec.resolution / 2.0
    kx, ky = 2.0 / (cmap.resolution * ww), 2.0 / (cmap.resolution * hh)
    theta = torch.stack(
        [
            torch.stack([-kx * half * sin, kx * half * cos, kx * (centre[:, 0] - ox) - 1.0], dim=-1),
            torch.stack([ky * half * cos, ky * half * sin, ky * (centre[:, 1] - oy) - 1.0], dim=-1),
        ],
        dim=1,
    )  # [M, 2, 3]
    grid = _affine_grid(theta, p)  # [M, P, P, 2]
    img = cmap.stacked.to(grid.dtype)[None]  # [1, 3, H, W]
    out = F.grid_sample(img, grid.reshape(1, m * p, p, 2), mode="bilinear", padding_mode="zeros", align_corners=False)
    out = out[0].reshape(3, m, p * p)  # [3, M, P*P]
    rot = torch.stack([torch.stack([cos, sin], -1), torch.stack([-sin, cos], -1)], dim=1)  # [M, 2, 2] world -> agent
    vel = torch.bmm(rot, out[1:].permute(1, 0, 2))  # [M, 2, P*P]
    patches = torch.cat([out[0][:, None], vel], dim=1)  # [M, 3, P*P]
    return patches.reshape(*lead, 3, p, p)
