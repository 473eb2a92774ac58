"""POST /predict in-process: shapes, order, seeds, limits, and every kind of bad input answered 4xx."""

from __future__ import annotations

import base64
import gzip
import json
import math
from typing import Any

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from pydantic import ValidationError

from service.schemas import PredictRequest
from service.settings import Settings
from tests.service.conftest import FakeCVM, agent, body, client_for, make_registry
from wagdat.layout import SPEED

pytestmark = pytest.mark.anyio

STRAIGHT = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]  # 2 m/s along +x at dt 0.5


def two_scenes() -> dict[str, Any]:
    """Two scenes (a vehicle and a pedestrian, then a vehicle), K = 3, 4 steps, seeded."""
    return body(
        [[agent("z", STRAIGHT), agent("a", [[0, 0, 1.0], [0, 1, 1.0]], "pedestrian")], [agent("m", STRAIGHT)]],
        num_samples=3,
        horizon_steps=4,
        seed=5,
    )


async def test_shapes_order_and_fields(settings: Settings, fake: FakeCVM) -> None:
    req = two_scenes()
    async with client_for(settings, make_registry(fake)) as c:
        r = await c.post("/predict", json=req)
    assert r.status_code == 200, r.text
    out = r.json()
    assert (out["model"], out["model_version"], out["dt"]) == ("fake", "builtin", 0.5)
    assert (out["horizon_steps"], out["num_samples"]) == (4, 3)
    assert [s["scene_id"] for s in out["scenes"]] == ["s0", "s1"]
    assert [a["agent_id"] for a in out["scenes"][0]["agents"]] == ["z", "a"]
    assert all(s["context_used"] is False for s in out["scenes"])
    samples = out["scenes"][0]["agents"][0]["samples"]
    assert len(samples) == 3 and all(len(t) == 4 and all(len(p) == 3 for p in t) for t in samples)


async def test_base64_samples_are_the_list_samples(settings: Settings, fake: FakeCVM) -> None:
    req = two_scenes()
    async with client_for(settings, make_registry(fake)) as c:
        lists = (await c.post("/predict", json=req)).json()
        packed = (await c.post("/predict", json={**req, "samples_encoding": "base64"})).json()
    assert [s["scene_id"] for s in packed["scenes"]] == ["s0", "s1"]
    for plain, scene in zip(lists["scenes"], packed["scenes"], strict=True):
        assert [a["agent_id"] for a in scene["agents"]] == [a["agent_id"] for a in plain["agents"]]
        assert all("samples" not in a for a in scene["agents"]) and "samples_base64" not in plain
        raw = base64.b64decode(scene["samples_base64"], validate=True)
        got = np.frombuffer(raw, dtype="<f4").reshape(len(plain["agents"]), 3, 4, 3)
        expected = np.asarray([a["samples"] for a in plain["agents"]], dtype=np.float32)
        np.testing.assert_array_equal(got, expected)  # the same rounded values, as float32


async def test_defaults_and_noiseless_values(settings: Settings) -> None:
    exact = FakeCVM(noise=0.0)
    async with client_for(settings, make_registry(exact)) as c:
        r = await c.post("/predict", json=body([[agent("a", STRAIGHT)]]))
    out = r.json()
    assert out["num_samples"] == 20 and out["horizon_steps"] == 6
    # 2 m/s along +x from x = 2: 3, 4, ... 8 m.
    first = out["scenes"][0]["agents"][0]["samples"][0]
    assert [p[0] for p in first] == pytest.approx([3.0, 4.0, 5.0, 6.0, 7.0, 8.0])
    assert all(p[1] == 0.0 and p[2] == 0.0 for p in first)


async def test_same_seed_same_samples_other_seed_differs(settings: Settings, fake: FakeCVM) -> None:
    req = body([[agent("a", STRAIGHT), agent("b", STRAIGHT)]], num_samples=4, seed=123)
    async with client_for(settings, make_registry(fake)) as c:
        one = (await c.post("/predict", json=req)).json()
        two = (await c.post("/predict", json=req)).json()
        other = (await c.post("/predict", json={**req, "seed": 124})).json()
    assert one == two
    assert one["scenes"] != other["scenes"]


async def test_model_selection_and_default(settings: Settings) -> None:
    a, b = FakeCVM(name="alpha", horizon_steps=3), FakeCVM(name="beta", horizon_steps=8)
    async with client_for(settings, make_registry(a, b, default="beta")) as c:
        assert (await c.post("/predict", json=body([[agent("x", STRAIGHT)]]))).json()["model"] == "beta"
        r = await c.post("/predict", json=body([[agent("x", STRAIGHT)]], model="alpha"))
        assert r.json()["model"] == "alpha" and r.json()["horizon_steps"] == 3
        r = await c.post("/predict", json=body([[agent("x", STRAIGHT)]], model="alpha", horizon_steps=4))
        assert r.status_code == 422
        assert r.json()["detail"][0]["loc"] == ["body", "horizon_steps"]


def _wagdat(select: str) -> Any:
    """A small untrained Social-WaGDAT (trajectories only) with a non-zero decoder head, served as "wagdat"."""
    from wagdat.model import SocialWaGDAT

    torch.manual_seed(0)
    extra = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6}
    model = SocialWaGDAT.from_config({"variant": "T", "latent": {"sample_select": select}}, extra).eval()
    torch.nn.init.normal_(model.decoder.core.head.weight, std=0.1)
    return model


async def test_a_model_with_quantile_noise_is_listed_and_answers(settings: Settings) -> None:
    from wagdat.model import SocialWaGDAT

    torch.manual_seed(0)
    extra = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6}
    latent = {"sample_select": "kmedoids", "sample_noise": "quantile"}
    model = SocialWaGDAT.from_config({"variant": "T", "latent": latent}, extra).eval()
    scene = [[agent("a", STRAIGHT), agent("b", [[5.0, 3.0], [5.0, 2.0], [5.0, 1.0]])]]
    async with client_for(settings, make_registry(model)) as c:
        (listed,) = (await c.get("/v1/models")).json()["models"]
        assert (listed["sample_select"], listed["sample_noise"]) == ("kmedoids", "quantile")
        r = await c.post("/predict", json=body(scene, num_samples=4, seed=3))
        assert r.status_code == 200, r.text
        assert np.isfinite(np.array(r.json()["scenes"][0]["agents"][0]["samples"])).all()


async def test_a_request_picks_the_sample_selection_of_a_model_that_offers_it(settings: Settings) -> None:
    km, fake = _wagdat("kmeans"), FakeCVM()
    scene = [[agent("a", STRAIGHT), agent("b", [[5.0, 3.0], [5.0, 2.0], [5.0, 1.0]])]]
    async with client_for(settings, make_registry(km, fake)) as c:
        models = (await c.get("/v1/models")).json()["models"]
        listed = {m["name"]: (m["sample_select"], m["sample_order"], m["sample_noise"]) for m in models}
        assert listed == {"wagdat": ("kmeans", "draw", "random"), "fake": (None, None, None)}
        answers = {}
        for select in (None, "kmeans", "iid", "kmedoids"):
            extra = {} if select is None else {"sample_select": select}
            r = await c.post("/predict", json=body(scene, num_samples=4, seed=3, **extra))
            assert r.status_code == 200, r.text
            answers[select] = r.json()
        assert (await c.post("/predict", json=body(scene, seed=3))).json()["model"] == "wagdat"
        r = await c.post("/predict", json=body(scene, model="fake"))
        assert r.status_code == 200 and r.json()["sample_select"] is None
        r = await c.post("/predict", json=body(scene, sample_select="pam"))
        assert r.status_code == 422 and "sample_select" in r.text
    assert [answers[s]["sample_select"] for s in (None, "kmeans", "iid", "kmedoids")] == [
        "kmeans",
        "kmeans",
        "iid",
        "kmedoids",
    ]
    samples = {s: np.array([a["samples"] for a in answers[s]["scenes"][0]["agents"]]) for s in answers}
    np.testing.assert_array_equal(samples[None], samples["kmeans"])
    assert not np.allclose(samples["iid"], samples["kmeans"])
    # "iid" is the model's own i.i.d. sampling: the same samples as the same weights with latent.sample_select iid.
    async with client_for(settings, make_registry(_wagdat("iid"))) as c:
        plain = (await c.post("/predict", json=body(scene, num_samples=4, seed=3))).json()
    assert plain["sample_select"] == "iid"
    np.testing.assert_allclose(np.array([a["samples"] for a in plain["scenes"][0]["agents"]]), samples["iid"])


async def test_mode_mean_answers_the_single_best_guess(settings: Settings) -> None:
    from wagdat.model import SocialWaGDAT

    torch.manual_seed(0)
    extra = {"dt": 0.5, "history_steps": 4, "horizon_steps": 6}
    latent = {"point_latent": True, "point_decoder": True}
    model = SocialWaGDAT.from_config({"variant": "T+C+K", "latent": latent}, extra).eval()
    for head in (model.decoder.core.head, model.point_decoder.core.head):  # trained-like, and not equal
        torch.nn.init.normal_(head.weight, std=0.1)
    scene = [[agent("a", STRAIGHT), agent("b", [[5.0, 3.0], [5.0, 2.0], [5.0, 1.0]])]]
    async with client_for(settings, make_registry(model)) as c:

        async def ask(**kw: Any) -> tuple[dict[str, Any], np.ndarray]:
            r = await c.post("/predict", json=body(scene, num_samples=3, **kw))
            assert r.status_code == 200, r.text
            out = r.json()
            return out, np.array([a["samples"] for a in out["scenes"][0]["agents"]])  # [N, K, T, 3]

        mean, one = await ask(mode="mean", seed=1)
        _, other = await ask(mode="mean", seed=2)
        sampled, samples = await ask(seed=1)
        r = await c.post("/predict", json=body(scene, mode="median"))
        assert r.status_code == 422 and "mode" in r.text
    assert (mean["mode"], sampled["mode"]) == ("mean", "sample")
    np.testing.assert_array_equal(one, other)  # deterministic: the seed does not matter
    np.testing.assert_array_equal(one, np.repeat(one[:, :1], 3, axis=1))  # the one guess in each of the K places
    assert not np.allclose(one[:, 0], samples[:, 0])
    # what the model's own predict(mode="mean") gives, through the point decoder
    from service.convert import scenes_to_batch
    from service.schemas import SceneInput

    served = make_registry(model).models["wagdat"]
    converted = scenes_to_batch([SceneInput.model_validate(body(scene)["scenes"][0])], served.info, {}, None)
    direct = model.predict(converted.batch, 1, mode="mean")[0, :2, 0].numpy()  # [N, T, 3]
    np.testing.assert_allclose(one[:, 0], direct, atol=1e-5)


def _nan_body() -> bytes:
    return json.dumps(body([[agent("a", [[0.0, math.nan], [1.0, 0.0]])]])).encode()  # json.dumps writes NaN


BAD: list[tuple[str, Any, list[Any]]] = [
    ("nan", _nan_body(), ["body", "scenes", 0, "agents", 0, "history", 0, 1]),
    (
        "infinity",
        b'{"scenes":[{"scene_id":"s","agents":[{"agent_id":"a","kind":"vehicle","history":[[0,Infinity],[1,0]]}]}]}',
        ["body", "scenes", 0, "agents", 0, "history", 0, 1],
    ),
    ("one value", body([[agent("a", [[0.0], [1.0, 0.0]])]]), ["body", "scenes", 0, "agents", 0, "history", 0]),
    (
        "four values",
        body([[agent("a", [[0, 0, 0, 0], [1, 0, 0, 0]])]]),
        ["body", "scenes", 0, "agents", 0, "history", 0],
    ),
    ("mixed arity", body([[agent("a", [[0, 0], [1, 0, 0]])]]), ["body", "scenes", 0, "agents", 0, "history"]),
    ("one point", body([[agent("a", [[0, 0]])]]), ["body", "scenes", 0, "agents", 0, "history"]),
    ("duplicate ids", body([[agent("a", STRAIGHT), agent("a", STRAIGHT)]]), ["body", "scenes", 0, "agents"]),
    ("empty scene", body([[]]), ["body", "scenes", 0, "agents"]),
    ("no scenes", {"scenes": []}, ["body", "scenes"]),
    ("too many scenes", body([[agent("a", STRAIGHT)]] * 257), ["body", "scenes"]),
    ("too many agents", body([[agent(str(i), STRAIGHT) for i in range(257)]]), ["body", "scenes", 0, "agents"]),
    ("k zero", body([[agent("a", STRAIGHT)]], num_samples=0), ["body", "num_samples"]),
    ("k too big", body([[agent("a", STRAIGHT)]], num_samples=101), ["body", "num_samples"]),
    ("k float", body([[agent("a", STRAIGHT)]], num_samples=2.0), ["body", "num_samples"]),
    ("horizon zero", body([[agent("a", STRAIGHT)]], horizon_steps=0), ["body", "horizon_steps"]),
    ("horizon past model", body([[agent("a", STRAIGHT)]], horizon_steps=7), ["body", "horizon_steps"]),
    ("unknown model", body([[agent("a", STRAIGHT)]], model="nope"), ["body", "model"]),
    ("unknown kind", body([[agent("a", STRAIGHT, "tram")]]), ["body", "scenes", 0, "agents", 0, "kind"]),
    (
        "string coordinate",
        body([[agent("a", [["0", 0], [1, 0]])]]),
        ["body", "scenes", 0, "agents", 0, "history", 0, 0],
    ),
    ("history not a list", body([[agent("a", "abc")]]), ["body", "scenes", 0, "agents", 0, "history"]),  # type: ignore[arg-type]
    ("huge coordinate", body([[agent("a", [[1e30, 0], [1, 0]])]]), ["body", "scenes", 0, "agents", 0, "history", 0, 0]),
    ("extra field", {**body([[agent("a", STRAIGHT)]]), "samples": 3}, ["body", "samples"]),
    ("missing scenes", {"num_samples": 3}, ["body", "scenes"]),
    ("not json", b"{scenes: [", ["body", 1]),
    ("json array", [1, 2], ["body"]),
    ("negative seed", body([[agent("a", STRAIGHT)]], seed=-1), ["body", "seed"]),
    ("unknown encoding", body([[agent("a", STRAIGHT)]], samples_encoding="npy"), ["body", "samples_encoding"]),
    ("unknown selection", body([[agent("a", STRAIGHT)]], sample_select="nms"), ["body", "sample_select"]),
    ("selection on a baseline", body([[agent("a", STRAIGHT)]], sample_select="iid"), ["body", "sample_select"]),
]


@pytest.mark.parametrize(("case", "payload", "loc"), BAD, ids=[b[0] for b in BAD])
async def test_bad_input_is_4xx_naming_the_field(
    settings: Settings, fake: FakeCVM, case: str, payload: Any, loc: list[Any]
) -> None:
    content = payload if isinstance(payload, bytes) else json.dumps(payload).encode()
    async with client_for(settings, make_registry(fake)) as c:
        r = await c.post("/predict", content=content, headers={"content-type": "application/json"})
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert isinstance(detail, list) and detail
    assert all(set(item) == {"loc", "msg", "type"} and item["msg"] for item in detail)
    assert loc in [item["loc"] for item in detail], detail


async def test_settings_limits_are_enforced(tmp_path: Any, fake: FakeCVM) -> None:
    s = Settings(model_dir=tmp_path, max_scenes=1, max_agents=1, max_samples=2, max_history_points=3)
    async with client_for(s, make_registry(fake)) as c:
        cases = [
            (body([[agent("a", STRAIGHT)]] * 2), ["body", "scenes"]),
            (body([[agent("a", STRAIGHT), agent("b", STRAIGHT)]]), ["body", "scenes", 0, "agents"]),
            (body([[agent("a", STRAIGHT)]], num_samples=3), ["body", "num_samples"]),
            (body([[agent("a", STRAIGHT + [[3.0, 0.0]])]]), ["body", "scenes", 0, "agents", 0, "history"]),
        ]
        for payload, loc in cases:
            r = await c.post("/predict", json=payload)
            assert r.status_code == 422 and r.json()["detail"][0]["loc"] == loc


async def test_wrong_content_type_is_named(settings: Settings, fake: FakeCVM) -> None:
    async with client_for(settings, make_registry(fake)) as c:
        r = await c.post(
            "/predict", content=json.dumps(body([[agent("a", STRAIGHT)]])), headers={"content-type": "text/plain"}
        )
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["header", "content-type"]


async def test_non_finite_model_output_is_422_not_500(settings: Settings) -> None:
    class FarOut(FakeCVM):
        """Overflows out of its range (as a float32 model may): inf for speeds above 1000 m/s."""

        def predict(self, batch: Any, num_samples: int, **kw: Any) -> Any:
            out = super().predict(batch, num_samples, **kw)
            return out * math.inf if bool((batch.history[..., SPEED] > 1000).any()) else out

    async with client_for(settings, make_registry(FarOut())) as c:
        ok = await c.post("/predict", json=body([[agent("a", STRAIGHT)]]))
        r = await c.post("/predict", json=body([[agent("a", [[0.0, 0.0], [5000.0, 0.0]])]]))
    assert ok.status_code == 200
    assert r.status_code == 422 and r.json()["detail"][0]["type"] == "non_finite_prediction"


points = st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=0, max_size=4)
agents = st.fixed_dictionaries(
    {
        "agent_id": st.one_of(st.text(max_size=3), st.integers()),
        "kind": st.sampled_from(["vehicle", "pedestrian", "bus", 3]),
        "history": st.lists(points, max_size=4),
    }
)
bodies = st.one_of(
    st.fixed_dictionaries(
        {
            "scenes": st.lists(
                st.fixed_dictionaries({"scene_id": st.text(max_size=3), "agents": st.lists(agents, max_size=3)}),
                max_size=3,
            )
        },
        optional={
            "num_samples": st.one_of(st.integers(-5, 200), st.floats(), st.none()),
            "horizon_steps": st.one_of(st.integers(-5, 20), st.text(max_size=2)),
            "seed": st.integers(-(2**70), 2**70),
            "model": st.sampled_from(["fake", "other", ""]),
        },
    ),
    st.recursive(
        st.none() | st.booleans() | st.floats() | st.text(max_size=4),
        lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=3), c, max_size=3),
        max_leaves=8,
    ),
)


@hsettings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(payload=bodies)
def test_generated_bodies_never_give_a_server_error(settings: Settings, payload: Any) -> None:
    import anyio

    async def run() -> None:
        async with client_for(settings, make_registry(FakeCVM())) as c:
            r = await c.post(
                "/predict", content=json.dumps(payload).encode(), headers={"content-type": "application/json"}
            )
        assert r.status_code in (200, 422), r.text
        out = r.json()
        if r.status_code == 200:
            assert len(out["scenes"]) == len(payload["scenes"])
        else:
            assert out["detail"] and all(isinstance(i["loc"], list) and i["msg"] for i in out["detail"])

    anyio.run(run)


@st.composite
def near_valid_bodies(draw: st.DrawFn) -> dict[str, Any]:
    """A valid /predict body, then with probability 1/2 one field spoiled (the errors FastAPI names must agree)."""
    finite = st.floats(-1e4, 1e4, width=32) | st.integers(-(10**4), 10**4)
    scenes = []
    for i in range(draw(st.integers(1, 2))):
        agents = []
        for j in range(draw(st.integers(1, 3))):
            arity = draw(st.sampled_from([2, 3]))
            points = draw(st.lists(st.lists(finite, min_size=arity, max_size=arity), min_size=2, max_size=5))
            agent: dict[str, Any] = {"agent_id": f"a{j}", "kind": draw(st.sampled_from(["vehicle", "pedestrian"]))}
            agent |= draw(st.fixed_dictionaries({}, optional={"length": st.floats(0.5, 20), "width": st.none()}))
            agents.append({**agent, "history": points})
        scenes.append({"scene_id": f"s{i}", "agents": agents} | draw(st.sampled_from([{}, {"network": "roundabout"}])))
    payload: dict[str, Any] = {"scenes": scenes} | draw(
        st.fixed_dictionaries(
            {},
            optional={
                "num_samples": st.integers(1, 100),
                "seed": st.integers(0, 2**32),
                "samples_encoding": st.sampled_from(["list", "base64"]),
                "mode": st.sampled_from(["sample", "mean"]),
            },
        )
    )
    if draw(st.booleans()):
        spoiled = payload["scenes"][0]["agents"][0]
        key, value = draw(
            st.sampled_from(
                [
                    ("history", [[0.0, 0.0], [1.0, 0.0, 0.0]]),
                    ("history", [[0.0, 0.0]]),
                    ("kind", "tram"),
                    ("length", 1e9),
                    ("agent_id", ""),
                    ("width", "1.8"),
                    ("extra", 1),
                ]
            )
        )
        spoiled[key] = value
    return payload


@hsettings(max_examples=300, deadline=None)
@given(payload=near_valid_bodies() | bodies)
def test_one_pass_json_validation_agrees_with_fastapis(payload: Any) -> None:
    # The /predict route validates a JSON body with PredictRequest.model_validate_json and hands anything it
    # rejects to FastAPI (json.loads, then validation): the two must accept the same bodies, as the same request.
    raw = json.dumps(payload).encode()
    try:
        two_pass: PredictRequest | None = PredictRequest.model_validate(json.loads(raw))
    except ValidationError:
        two_pass = None
    try:
        one_pass: PredictRequest | None = PredictRequest.model_validate_json(raw)
    except ValidationError:
        one_pass = None
    assert (one_pass is None) == (two_pass is None)
    if one_pass is not None and two_pass is not None:
        assert one_pass == two_pass and one_pass.model_fields_set == two_pass.model_fields_set


async def test_far_from_the_origin_predicts_as_near_it(settings: Settings) -> None:
    # UTM-like coordinates: 9,900 km out, float32 steps are 1 m; the service shifts each scene in float64, so the
    # model's answer there is its answer near the origin, moved.
    from wagdat.model import SocialWaGDAT

    torch.manual_seed(0)
    model = SocialWaGDAT.from_config({"variant": "T+C+K"}, {"dt": 0.5, "history_steps": 4, "horizon_steps": 6}).eval()
    torch.nn.init.normal_(model.decoder.core.head.weight, std=0.1)
    track = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [8.0, 0.1, 0.02], [12.0, 0.3, 0.05]]
    other = [[20.0, 8.0], [20.0, 5.0], [20.0, 2.0]]
    out = {}
    async with client_for(settings, make_registry(model)) as c:
        for dx, dy in ((0.0, 0.0), (9_900_123.4, 9_899_876.6)):
            moved = [[[x + dx, y + dy, *rest] for x, y, *rest in h] for h in (track, other)]
            scene = [[agent("a", moved[0]), agent("b", moved[1])]]
            r = await c.post("/predict", json=body(scene, num_samples=4, seed=3))
            assert r.status_code == 200, r.text
            samples = np.array([a["samples"] for a in r.json()["scenes"][0]["agents"]])  # [N, K, T, 3]
            samples[..., 0] -= dx
            samples[..., 1] -= dy
            out[dx] = samples
    near, far = out[0.0], out[9_900_123.4]
    assert np.abs(near[..., :2]).max() > 5.0  # they went somewhere
    np.testing.assert_allclose(far, near, atol=1e-3)


async def test_a_request_past_the_point_limit_is_422(tmp_path: Any, fake: FakeCVM) -> None:
    # FakeCVM predicts 6 steps: 3 agents x 2 samples x 6 steps = 36 points.
    s = Settings(model_dir=tmp_path, max_predicted_points=30)
    three = [[agent(name, STRAIGHT) for name in "abc"]]
    async with client_for(s, make_registry(fake)) as c:
        big = await c.post("/predict", json=body(three, num_samples=2))
        shorter = await c.post("/predict", json=body(three, num_samples=2, horizon_steps=5))  # 30 points
        fewer = await c.post("/predict", json=body([three[0][:2]], num_samples=2))  # 24 points
    assert big.status_code == 422
    item = big.json()["detail"][0]
    assert item["type"] == "limit_exceeded" and item["loc"] == ["body", "scenes"]
    assert "3 agents x 2 samples x 6 steps = 36" in item["msg"] and "limit of 30" in item["msg"]
    assert shorter.status_code == 200 and fewer.status_code == 200


async def test_a_compressed_body_is_415_and_a_json_like_content_type_is_named(
    settings: Settings, fake: FakeCVM
) -> None:
    raw = json.dumps(body([[agent("a", STRAIGHT)]])).encode()
    async with client_for(settings, make_registry(fake)) as c:
        zipped = await c.post(
            "/predict",
            content=gzip.compress(raw),
            headers={"content-type": "application/json", "content-encoding": "gzip"},
        )
        text_json = await c.post("/predict", content=raw, headers={"content-type": "text/json"})
        plus_json = await c.post("/predict", content=raw, headers={"content-type": "application/vnd.x+json"})
    assert zipped.status_code == 415
    assert zipped.json()["detail"][0]["type"] == "unsupported_content_encoding"
    assert "gzip" in zipped.json()["detail"][0]["msg"]
    assert text_json.status_code == 422
    assert text_json.json()["detail"][0]["loc"] == ["header", "content-type"]
    assert plus_json.status_code == 200  # FastAPI reads application/*+json as JSON


async def test_a_body_that_cannot_be_parsed_says_why(settings: Settings, fake: FakeCVM) -> None:
    async with client_for(settings, make_registry(fake)) as c:
        deep = await c.post("/predict", content=b"[" * 5000 + b"]" * 5000, headers={"content-type": "application/json"})
    assert deep.status_code == 422
    assert "nested too deeply" in deep.json()["detail"][0]["msg"]
