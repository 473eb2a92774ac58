"""JSON scenes -> SceneBatch: alignment, masks, speeds and headings computed by hand."""

from __future__ import annotations

import math

import pytest
import torch

from service.convert import MIN_DISPLACEMENT, samples_to_scenes, scenes_to_batch
from service.schemas import SceneInput
from wagdat.layout import HEADING, SPEED, AgentKind, X, Y
from wagdat.predictor import PredictorInfo

INFO = PredictorInfo(name="t", kind="vehicle", dt=0.5, history_steps=3, horizon_steps=2)


def scene(*agents: dict, scene_id: str = "s") -> SceneInput:
    return SceneInput.model_validate({"scene_id": scene_id, "agents": list(agents)})


def test_short_history_is_right_aligned_and_masked() -> None:
    # Two points, 1 m apart along +y in 0.5 s: 2 m/s, heading pi/2; the first point takes the forward speed.
    s = scene({"agent_id": "a", "kind": "pedestrian", "history": [[1.0, 1.0], [1.0, 2.0]]})
    conv = scenes_to_batch([s], INFO)
    b = conv.batch
    assert b.history.shape == (1, 1, 3, 4)
    assert b.history_mask.tolist() == [[[False, True, True]]]
    assert b.history[0, 0, 0].tolist() == [0.0, 0.0, 0.0, 0.0]  # masked step holds zeros
    assert b.history[0, 0, 1:, Y].tolist() == [1.0, 2.0]
    assert b.history[0, 0, 1:, SPEED].tolist() == [2.0, 2.0]
    assert b.history[0, 0, 1:, HEADING].tolist() == pytest.approx([math.pi / 2] * 2)
    assert b.kind[0, 0] == AgentKind.PEDESTRIAN
    assert math.isnan(b.length[0, 0]) and math.isnan(b.width[0, 0])


def test_long_history_keeps_most_recent_and_uses_older_point_for_speed() -> None:
    # x = 0, 1, 3, 6, 10: the last three are kept (3, 6, 10); their backward speeds are 2/0.5, 3/0.5, 4/0.5.
    s = scene({"agent_id": "a", "kind": "vehicle", "history": [[0, 0], [1, 0], [3, 0], [6, 0], [10, 0]]})
    conv = scenes_to_batch([s], INFO)
    h = conv.batch.history[0, 0]
    assert conv.batch.history_mask.all()
    assert h[:, X].tolist() == [3.0, 6.0, 10.0]
    assert h[:, SPEED].tolist() == [4.0, 6.0, 8.0]
    assert h[:, HEADING].tolist() == [0.0, 0.0, 0.0]


def test_given_heading_is_kept_and_wrapped() -> None:
    s = scene({"agent_id": "a", "kind": "vehicle", "history": [[0, 0, 0.5], [3, 4, 0.5 + 2 * math.pi]]})
    h = scenes_to_batch([s], INFO).batch.history[0, 0]
    assert h[1:, HEADING].tolist() == pytest.approx([0.5, 0.5], abs=1e-6)
    assert h[1:, SPEED].tolist() == [10.0, 10.0]  # |(3, 4)| / 0.5


def test_standing_agent_holds_heading_it_arrived_with() -> None:
    # Moves along -x, then stands still (displacement below MIN_DISPLACEMENT): heading stays pi.
    tiny = MIN_DISPLACEMENT / 10
    s = scene({"agent_id": "a", "kind": "vehicle", "history": [[2, 0], [1, 0], [1 - tiny, 0]]})
    h = scenes_to_batch([s], INFO).batch.history[0, 0]
    assert h[:, HEADING].abs().tolist() == pytest.approx([math.pi] * 3)
    never = scene({"agent_id": "b", "kind": "vehicle", "history": [[5, 5], [5, 5]]})
    assert scenes_to_batch([never], INFO).batch.history[0, 0, 1:, HEADING].tolist() == [0.0, 0.0]


def test_padding_across_scenes_and_order() -> None:
    s0 = scene({"agent_id": "a", "kind": "vehicle", "history": [[0, 0], [1, 0]]}, scene_id="s0")
    s1 = scene(
        {"agent_id": "b", "kind": "cyclist", "length": 1.8, "width": 0.6, "history": [[0, 0], [0, 1]]},
        {"agent_id": "c", "kind": "vehicle", "history": [[9, 9], [9, 8]]},
        scene_id="s1",
    )
    conv = scenes_to_batch([s0, s1], INFO)
    b = conv.batch
    assert b.history.shape == (2, 2, 3, 4)
    assert b.agent_mask.tolist() == [[True, False], [True, True]]
    assert not b.history_mask[0, 1].any() and (b.history[0, 1] == 0).all()
    assert b.kind[1].tolist() == [AgentKind.CYCLIST, AgentKind.VEHICLE]
    assert b.length[1, 0].item() == pytest.approx(1.8) and b.width[1, 0].item() == pytest.approx(0.6)
    assert conv.num_agents == [1, 2] and conv.context_used == [False, False]

    samples = torch.zeros(2, 2, 1, 2, 3)  # [B, N, K, T_f, 3]
    samples[1, 1] = 7.0
    samples[0, 1] = float("nan")  # padding: never read
    out = samples_to_scenes(samples, [s0, s1], conv)
    assert out is not None
    assert [s["scene_id"] for s in out] == ["s0", "s1"]
    assert [a["agent_id"] for a in out[1]["agents"]] == ["b", "c"]
    assert out[1]["agents"][1]["samples"].tolist() == [[[7.0] * 3] * 2]
    samples[1, 0, 0, 0, 0] = float("inf")
    assert samples_to_scenes(samples, [s0, s1], conv) is None


def test_unknown_network_means_no_context() -> None:
    s = SceneInput.model_validate(
        {
            "scene_id": "s",
            "network": "nowhere",
            "agents": [{"agent_id": "a", "kind": "vehicle", "history": [[0, 0], [1, 0]]}],
        }
    )
    conv = scenes_to_batch([s], INFO, context_maps={"roundabout": object()}, patch_spec=object())
    assert conv.context_used == [False] and conv.batch.context_history is None


def test_mixed_lengths_and_arities_match_each_agent_alone() -> None:
    # One batch of agents whose histories differ in length and arity (the per-agent path) against the same
    # agents one by one (the one-array path): the same rows, masks and attributes.
    agents = [
        {"agent_id": "a", "kind": "vehicle", "length": 4.5, "history": [[0, 0], [1, 0.5]]},
        {"agent_id": "b", "kind": "pedestrian", "history": [[0, 0, 0.1], [0.5, 0, 0.2], [1, 0.1, 0.3], [2, 0, 4.0]]},
        {"agent_id": "c", "kind": "cyclist", "width": 0.7, "history": [[5, 5], [5, 6], [5.5, 7]]},
    ]
    together = scenes_to_batch([scene(*agents)], INFO).batch
    for i, agent in enumerate(agents):
        alone = scenes_to_batch([scene(agent)], INFO).batch
        assert torch.equal(together.history[0, i], alone.history[0, 0])
        assert torch.equal(together.history_mask[0, i], alone.history_mask[0, 0])
        assert together.kind[0, i] == alone.kind[0, 0]
        for attr in ("length", "width"):
            a, b = getattr(together, attr)[0, i].item(), getattr(alone, attr)[0, 0].item()
            assert (math.isnan(a) and math.isnan(b)) or a == b


def test_far_scenes_are_shifted_by_whole_kilometres_and_back() -> None:
    # A UTM-like track 9,900 km out, and the same track near the origin: float32 holds 1 m steps out there, so the
    # batch carries the far scene shifted by 9,900 km in float64; its samples come back shifted again.
    track = [[123.0, 45.0], [124.5, 45.2], [126.0, 45.5]]
    far = [[9_900_000.0 + x, 9_900_000.0 + y] for x, y in track]
    conv_far = scenes_to_batch([scene({"agent_id": "a", "kind": "vehicle", "history": far})], INFO)
    conv_near = scenes_to_batch([scene({"agent_id": "a", "kind": "vehicle", "history": track})], INFO)
    assert conv_far.offsets.tolist() == [[9_900_000.0, 9_900_000.0]]
    assert conv_near.offsets.tolist() == [[0.0, 0.0]]  # within 500 m of the origin: not shifted
    assert torch.equal(conv_far.batch.history, conv_near.batch.history)
    samples = conv_far.batch.history[:, :, None, -1:, :3].clone()  # [B, N, K=1, T=1, 3]: the last pose
    out = samples_to_scenes(samples, [scene({"agent_id": "a", "kind": "vehicle", "history": far})], conv_far)
    assert out is not None
    assert out[0]["agents"][0]["samples"][0, 0, :2].tolist() == far[-1]  # exact: the shift is done in float64
    assert out[0]["agents"][0]["samples"][0, 0, 2] == pytest.approx(math.atan2(0.3, 1.5), abs=1e-5)


def test_each_scene_has_its_own_shift() -> None:
    s0 = scene({"agent_id": "a", "kind": "vehicle", "history": [[2400.0, -700.0], [2401.0, -700.0]]}, scene_id="s0")
    s1 = scene({"agent_id": "b", "kind": "vehicle", "history": [[10.0, 20.0], [11.0, 20.0]]}, scene_id="s1")
    conv = scenes_to_batch([s0, s1], INFO)
    assert conv.offsets.tolist() == [[2000.0, -1000.0], [0.0, 0.0]]
    assert conv.batch.history[0, 0, -1, :2].tolist() == [401.0, 300.0]
    assert conv.batch.history[1, 0, -1, :2].tolist() == [11.0, 20.0]


def test_the_context_map_moves_with_a_shifted_scene() -> None:
    # The same map and track 5,000 km out and at the origin give the same patches.
    from wagdat.data.context import ContextMap, PatchSpec

    gen = torch.Generator().manual_seed(0)
    density, velocity = torch.rand(80, 90, generator=gen), torch.randn(2, 80, 90, generator=gen)
    spec = PatchSpec(size=6, resolution=1.0, forward_offset=2.0)
    track = [[30.0, 40.0, 0.3], [31.0, 40.3, 0.3], [32.0, 40.6, 0.35]]
    patches = []
    for shift in (0.0, 5_000_000.0):
        cmap = ContextMap(density=density, velocity=velocity, origin_xy=(shift - 5.0, shift + 2.0), name="net")
        history = [[x + shift, y + shift, h] for x, y, h in track]
        s = SceneInput.model_validate(
            {"scene_id": "s", "network": "net", "agents": [{"agent_id": "a", "kind": "vehicle", "history": history}]}
        )
        conv = scenes_to_batch([s], INFO, context_maps={"net": cmap}, patch_spec=spec)
        assert conv.context_used == [True]
        patches.append(conv.batch.context_history)
    assert patches[0] is not None and patches[1] is not None
    assert patches[0].abs().sum() > 0
    torch.testing.assert_close(patches[1], patches[0], atol=1e-4, rtol=0)
