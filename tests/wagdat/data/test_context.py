from __future__ import annotations

import io
import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from wagdat.data.context import ContextMap, PatchSpec, _affine_grid, sample_patches
from wagdat.errors import UserError


def test_build_gives_exact_bins() -> None:
    xs = np.array([0.2, 0.7, 1.5, 3.2])
    ys = np.array([0.1, 0.3, 0.2, 2.9])
    vxs = np.array([1.0, 3.0, -1.0, 0.5])
    vys = np.array([0.0, 2.0, 4.0, -0.5])
    m = ContextMap.build(xs, ys, vxs, vys, resolution=1.0, name="t")
    assert m.origin_xy == (0.0, 0.0) and m.shape == (3, 4)
    expected = np.zeros((3, 4))
    expected[0, 0], expected[0, 1], expected[2, 3] = 1.0, 0.5, 0.5  # counts 2, 1, 1 over max 2
    np.testing.assert_allclose(m.density.numpy(), expected)
    assert m.velocity[:, 0, 0].tolist() == [2.0, 1.0]  # mean of (1, 0) and (3, 2)
    assert m.velocity[:, 0, 1].tolist() == [-1.0, 4.0]
    assert m.velocity[:, 2, 3].tolist() == [0.5, -0.5]
    assert float(m.velocity.abs().sum()) == pytest.approx(2 + 1 + 1 + 4 + 0.5 + 0.5)  # zero elsewhere


def test_build_negative_origin_is_on_the_grid() -> None:
    m = ContextMap.build(np.array([-2.5, 1.2]), np.array([-0.5, 0.4]), np.zeros(2), np.zeros(2), resolution=2.0)
    assert m.origin_xy == (-4.0, -2.0) and m.shape == (2, 3)
    assert m.density[0, 0] == 1.0 and m.density[1, 2] == 1.0


def _hot_map(point: tuple[float, float]) -> ContextMap:
    """A 41 x 41 m map centred on the origin with one hot cell containing ``point``."""
    density = torch.zeros(41, 41)
    j, i = int(math.floor(point[0] + 20.5)), int(math.floor(point[1] + 20.5))
    density[i, j] = 1.0
    return ContextMap(density=density, velocity=torch.zeros(2, 41, 41), origin_xy=(-20.5, -20.5))


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, math.pi, -math.pi / 2, math.pi / 4, -3 * math.pi / 4])
def test_heading_alignment_all_quadrants(heading: float) -> None:
    # Agent at the origin; the hot point lies 5 m forward and 1 m left. The patch (P=5) is centred 4 m ahead,
    # so the hot point is patch row 2 + 1 (forward), column 2 + 1 (left).
    spec = PatchSpec(size=5, resolution=1.0, forward_offset=4.0)
    f = (math.cos(heading), math.sin(heading))
    left = (-math.sin(heading), math.cos(heading))
    point = (5 * f[0] + 1 * left[0], 5 * f[1] + 1 * left[1])
    # For the diagonal headings the point is not a cell centre: build the map from that exact cell centre.
    cmap = _hot_map((round(point[0]), round(point[1])) if heading % (math.pi / 2) == 0 else point)
    patch = sample_patches(cmap, torch.zeros(2), torch.tensor(heading), spec)
    assert patch.shape == (3, 5, 5)
    d = patch[0]
    r, c = divmod(int(torch.argmax(d)), 5)
    assert (r, c) == (3, 3)
    if heading % (math.pi / 2) == 0:
        assert float(d[3, 3]) == pytest.approx(1.0, abs=1e-4) and float(d.sum()) == pytest.approx(1.0, abs=1e-4)


def test_rotated_patch_of_a_linear_map_matches_hand_values() -> None:
    # Bilinear interpolation of a linear field is exact between cell centres: d(x, y) = 0.01 (x + 2 y) + 0.5.
    h, w = 60, 60
    ox, oy = -30.0, -30.0
    yc, xc = torch.meshgrid(torch.arange(h) + oy + 0.5, torch.arange(w) + ox + 0.5, indexing="ij")
    dens = 0.01 * (xc + 2 * yc) + 0.5
    vel = torch.stack([torch.full((h, w), 2.0), torch.full((h, w), 1.0)])  # world (2, 1) m/s everywhere
    cmap = ContextMap(density=dens, velocity=vel, origin_xy=(ox, oy))
    spec = PatchSpec(size=4, resolution=1.5, forward_offset=2.0)
    xy = torch.tensor([3.0, -2.0])
    th = math.radians(30)
    patch = sample_patches(cmap, xy, torch.tensor(th), spec)
    cos, sin = math.cos(th), math.sin(th)
    cx, cy = 3.0 + 2.0 * cos, -2.0 + 2.0 * sin
    for u in range(4):
        for v in range(4):
            a, b = (u - 1.5) * 1.5, (v - 1.5) * 1.5  # forward, left
            px, py = cx + a * cos - b * sin, cy + a * sin + b * cos
            assert float(patch[0, u, v]) == pytest.approx(0.01 * (px + 2 * py) + 0.5, abs=1e-5)
    # World (2, 1) in the agent frame: forward 2 cos + 1 sin, left -2 sin + 1 cos.
    assert torch.allclose(patch[1], torch.tensor(2 * cos + sin), atol=1e-5)
    assert torch.allclose(patch[2], torch.tensor(-2 * sin + cos), atol=1e-5)


def test_velocity_rotation_facing_north() -> None:
    cmap = ContextMap(
        density=torch.ones(40, 40),
        velocity=torch.stack([torch.ones(40, 40), torch.zeros(40, 40)]),
        origin_xy=(-20.0, -20.0),
    )
    patch = sample_patches(cmap, torch.zeros(2), torch.tensor(math.pi / 2), PatchSpec(size=4, forward_offset=0.0))
    # Facing +y, world +x (east) is the agent's right: vx' = 0, vy' = -1.
    assert torch.allclose(patch[1], torch.zeros(4, 4), atol=1e-6)
    assert torch.allclose(patch[2], -torch.ones(4, 4), atol=1e-6)


def test_zeros_outside_the_map_and_batched_equals_single() -> None:
    gen = torch.Generator().manual_seed(0)
    cmap = ContextMap(
        density=torch.rand(30, 20, generator=gen), velocity=torch.randn(2, 30, 20, generator=gen), origin_xy=(5.0, -3.0)
    )
    spec = PatchSpec(size=6)
    far = sample_patches(cmap, torch.tensor([500.0, 500.0]), torch.tensor(0.3), spec)
    assert float(far.abs().sum()) == 0.0
    xy = torch.rand(2, 3, 4, 2, generator=gen) * 20 + torch.tensor([5.0, -3.0])
    hd = (torch.rand(2, 3, 4, generator=gen) - 0.5) * 2 * math.pi
    out = sample_patches(cmap, xy, hd, spec)
    assert out.shape == (2, 3, 4, 3, 6, 6)
    single = sample_patches(cmap, xy[1, 2, 3], hd[1, 2, 3], spec)
    assert torch.allclose(out[1, 2, 3], single, atol=1e-6)


def test_state_roundtrip_weights_only_and_npz(tmp_path) -> None:
    m = ContextMap.build(np.array([0.0, 3.5]), np.array([1.0, 2.0]), np.ones(2), np.zeros(2), name="roundabout")
    buf = io.BytesIO()
    torch.save({"extra": {"maps": {"roundabout": m.to_state()}}}, buf)
    buf.seek(0)
    state = torch.load(buf, weights_only=True)["extra"]["maps"]["roundabout"]
    back = ContextMap.from_state(state)
    assert torch.equal(back.density, m.density) and torch.equal(back.velocity, m.velocity)
    assert back.origin_xy == m.origin_xy and back.name == "roundabout" and back.resolution == 1.0
    m.save(tmp_path / "maps" / "roundabout.npz")
    loaded = ContextMap.load(tmp_path / "maps" / "roundabout.npz")
    assert torch.equal(loaded.density, m.density) and loaded.name == "roundabout"
    (tmp_path / "bad.npz").write_bytes(b"xx")
    with pytest.raises(UserError, match="bad.npz"):
        ContextMap.load(tmp_path / "bad.npz")
    with pytest.raises(UserError, match="version"):
        ContextMap.from_state(state | {"format_version": 7})


def test_half_state_reads_back_as_float32_within_rounding() -> None:
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, 40, 500), rng.uniform(0, 40, 500)
    m = ContextMap.build(x, y, rng.uniform(-43, 43, 500), rng.uniform(-5, 5, 500), name="ramp")
    state = m.to_state(half=True)
    assert state["density"].dtype == torch.float16 and state["velocity"].dtype == torch.float16
    back = ContextMap.from_state(state)
    assert back.density.dtype == torch.float32 and back.velocity.dtype == torch.float32
    assert float((back.density - m.density).abs().max()) <= 2.5e-4
    # float16 rounds to 11 significant bits: a relative error of at most 2^-11.
    assert torch.all((back.velocity - m.velocity).abs() <= m.velocity.abs() * 2.0**-11 + 1e-7)
    assert float(m.velocity.abs().max()) > 20  # the bound was checked on fast cells too


def test_patch_spec_validation() -> None:
    assert PatchSpec() == PatchSpec(size=16, resolution=1.0, forward_offset=4.0)
    with pytest.raises(ValueError, match="size"):
        PatchSpec(size=0)
    with pytest.raises(ValueError, match="resolution"):
        PatchSpec(resolution=-1.0)


def test_affine_grid_equals_torch_affine_grid() -> None:
    theta = torch.randn(50, 2, 3, generator=torch.Generator().manual_seed(0))
    for p in (1, 4, 16):
        expected = F.affine_grid(theta, [50, 1, p, p], align_corners=False)
        torch.testing.assert_close(_affine_grid(theta, p), expected, atol=1e-6, rtol=1e-6)
