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
