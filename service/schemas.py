"""The JSON contract of the service: request and response bodies, named by purpose.

Every body carries an example in the OpenAPI document. Errors share one body, ``ErrorResponse``:
``{"detail": [{"loc": [...], "msg": "...", "type": "..."}]}`` where ``loc`` is the path to the offending field
(``["body", "scenes", 0, "agents", 1, "history", 2]``), ``msg`` says what is wrong and ``type`` is a short code.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator
from pydantic.config import JsonDict

from service.settings import CONTRACT_MAX_AGENTS, CONTRACT_MAX_SAMPLES, CONTRACT_MAX_SCENES
from wagdat.config import SampleNoise, SampleSelect

# Coordinates beyond this many metres (or radians) are rejected: float32 inference loses all precision there.
MAX_ABS_COORDINATE = 1e7
MAX_HISTORY_POINTS = 100_000
MAX_ID_LENGTH = 128

Coordinate = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=-MAX_ABS_COORDINATE, le=MAX_ABS_COORDINATE)]
Point = Annotated[list[Coordinate], Field(min_length=2, max_length=3, description="[x, y] or [x, y, heading]")]
Identifier = Annotated[str, Field(strict=True, min_length=1, max_length=MAX_ID_LENGTH)]
AgentKindName = Literal["vehicle", "pedestrian", "cyclist"]

_STRICT = ConfigDict(extra="forbid", strict=True)

AGENT_EXAMPLE: JsonDict = {
    "agent_id": "veh_12",
    "kind": "vehicle",
    "length": 4.5,
    "width": 1.8,
    "history": [[10.0, 2.0, 0.0], [14.0, 2.0, 0.0], [18.0, 2.1, 0.02], [22.0, 2.2, 0.03]],
}
SCENE_EXAMPLE: JsonDict = {
    "scene_id": "roundabout-t120",
    "network": "roundabout",
    "agents": [AGENT_EXAMPLE, {"agent_id": "veh_13", "kind": "vehicle", "history": [[0.0, 5.0], [3.0, 5.0]]}],
}
PREDICT_REQUEST_EXAMPLE: JsonDict = {
    "model": "wagdat",
    "num_samples": 2,
    "horizon_steps": 3,
    "seed": 7,
    "scenes": [SCENE_EXAMPLE],
}


class AgentHistory(BaseModel):
    """One agent's recent track, oldest point first, spaced by the model's ``dt``."""

    model_config = ConfigDict(**_STRICT, json_schema_extra={"examples": [AGENT_EXAMPLE]})

    agent_id: Identifier = Field(description="unique within its scene")
    kind: AgentKindName
    length: Annotated[float, Field(strict=True, gt=0, le=100, allow_inf_nan=False)] | None = Field(
        None, description="metres"
    )
    width: Annotated[float, Field(strict=True, gt=0, le=20, allow_inf_nan=False)] | None = Field(
        None, description="metres"
    )
    history: list[Point] = Field(
        min_length=2,
        max_length=MAX_HISTORY_POINTS,
        description=(
            "points [x, y, heading] (metres, radians counter-clockwise from +x) or [x, y] (heading inferred from "
            "motion), all of one arity; more than the model's history length: the most recent are used"
        ),
    )

    @field_validator("history")
    @classmethod
    def _one_arity(cls, history: list[list[float]]) -> list[list[float]]:
        arity = len(history[0])
        for i, point in enumerate(history):
            if len(point) != arity:
                raise ValueError(
                    f"point {i} has {len(point)} values but point 0 has {arity}: "
                    "all points of an agent are [x, y] or all are [x, y, heading]"
                )
        return history


class SceneInput(BaseModel):
    """Agents observed together at one instant."""

    model_config = ConfigDict(**_STRICT, json_schema_extra={"examples": [SCENE_EXAMPLE]})

    scene_id: Identifier
    network: Identifier | None = Field(
        None, description="a context map the model holds (see /v1/models); unknown or absent: no context"
    )
    agents: list[AgentHistory] = Field(min_length=1, max_length=CONTRACT_MAX_AGENTS)

    @field_validator("agents")
    @classmethod
    def _unique_ids(cls, agents: list[AgentHistory]) -> list[AgentHistory]:
        seen: set[str] = set()
        for agent in agents:
            if agent.agent_id in seen:
                raise ValueError(f"duplicate agent_id {agent.agent_id!r}: agent ids must be unique in a scene")
            seen.add(agent.agent_id)
        return agents


class PredictRequest(BaseModel):
    """``POST /predict``: sample futures for every agent of every scene."""

    model_config = ConfigDict(**_STRICT, json_schema_extra={"examples": [PREDICT_REQUEST_EXAMPLE]})

    model: Identifier | None = Field(None, description="a name from /v1/models; absent: the default vehicle model")
    num_samples: int = Field(20, ge=1, le=CONTRACT_MAX_SAMPLES, description="K, futures per agent")
    horizon_steps: int | None = Field(
        None, ge=1, le=10_000, description="steps to predict; absent: the model's trained horizon (also the maximum)"
    )
    seed: int | None = Field(
        None, ge=0, le=2**63 - 1, description="the same request with the same seed gives the same samples"
    )
    sample_select: SampleSelect | None = Field(
        None,
        description=(
            "how a model that offers the choice (its /v1/models 'sample_select' is not null) picks its K samples: "
            "'iid' (K independent prior draws, the faster), 'kmeans' (the K-means medoids of more draws, the "
            "model's sample_candidates per sample: samples that cover the distribution, at the cost of decoding "
            "the draws) or 'kmedoids' (the same draws, keeping the K of the least average displacement to the "
            "others: best-of-K error of the model's own distribution); absent: the model's own setting"
        ),
    )
    mode: Literal["sample", "mean"] = Field(
        "sample",
        description=(
            "'sample': K samples of the model's distribution; 'mean': the model's single best guess in each of the "
            "K places (the K = 1 prediction of `wagdat evaluate`: for Social-WaGDAT the prior's mean plus its "
            "learned offset, through the single sample's own decoder where it has one; the deterministic baselines' "
            "one trajectory; MM-MLP's likeliest mode), the same with or without a seed: ask num_samples 1 for it "
            "alone"
        ),
    )
    samples_encoding: Literal["list", "base64"] = Field(
        "list",
        description=(
            "'list': each agent's samples as nested JSON lists; 'base64': each scene's samples in one "
            "'samples_base64' string instead (~1.8x smaller, ~10x faster to decode for a client that reads arrays)"
        ),
    )
    scenes: list[SceneInput] = Field(min_length=1, max_length=CONTRACT_MAX_SCENES)


class AgentPrediction(BaseModel):
    agent_id: str
    samples: list[list[list[float]]] | None = Field(
        None,
        description=(
            "[K][horizon_steps][3]: x, y (metres), heading (radians) in the request's frame; absent with "
            "samples_encoding 'base64'"
        ),
    )


class ScenePrediction(BaseModel):
    scene_id: str
    context_used: bool = Field(description="whether the scene's network map fed the model")
    agents: list[AgentPrediction]
    samples_base64: str | None = Field(
        None,
        description=(
            "with samples_encoding 'base64' only: the scene's samples as little-endian float32 "
            "[agents][K][horizon_steps][3] (agents in the order of 'agents'), base64-encoded"
        ),
    )


PREDICT_RESPONSE_EXAMPLE: JsonDict = {
    "model": "wagdat",
    "model_version": "3f2a9c01b7de",
    "dt": 0.5,
    "horizon_steps": 2,
    "num_samples": 1,
    "sample_select": "iid",
    "mode": "sample",
    "scenes": [
        {
            "scene_id": "roundabout-t120",
            "context_used": True,
            "agents": [{"agent_id": "veh_12", "samples": [[[26.0, 2.3, 0.03], [30.0, 2.4, 0.03]]]}],
        }
    ],
}


class PredictResponse(BaseModel):
    """Samples per agent, scenes and agents in the order of the request."""

    model_config = ConfigDict(json_schema_extra={"examples": [PREDICT_RESPONSE_EXAMPLE]})

    model: str
    model_version: str = Field(description="content hash of the checkpoint; 'builtin' for parameter-free baselines")
    dt: float = Field(description="seconds between predicted points")
    horizon_steps: int
    num_samples: int
    sample_select: SampleSelect | None = Field(
        None, description="how the samples were picked; null for a model without the choice"
    )
    mode: Literal["sample", "mean"] = Field("sample", description="the request's mode")
    scenes: list[ScenePrediction]


class Limits(BaseModel):
    max_scenes: int
    max_agents_per_scene: int
    max_samples: int
    max_horizon_steps: int
    max_history_points: int
    max_body_bytes: int
    max_predicted_points: int = Field(description="agents x num_samples x horizon_steps of one request, all scenes")


class ModelDescription(BaseModel):
    name: str = Field(description="the value of 'model' in a request")
    version: str
    architecture: str = Field(description="the registered predictor class (wagdat, mm-mlp, cvm...)")
    kind: str = Field(description="the agents it was built for: vehicle or pedestrian")
    dt: float
    history_steps: int
    horizon_steps: int
    uses_context: bool
    context_maps: list[str] = Field(description="networks whose context map it holds")
    sample_select: SampleSelect | None = Field(
        None, description="how it picks its K samples unless a request says otherwise; null: no choice (baselines)"
    )
    sample_order: Literal["draw", "progress"] | None = Field(
        None,
        description=(
            "'progress': each agent's samples come sorted by the distance they travel, so the k-th samples of a "
            "scene form one joint hypothesis (every agent at the same rank of its speed); 'draw': as drawn (the "
            "agents' samples pair at random); null: the model's own order (baselines)"
        ),
    )
    sample_noise: SampleNoise | None = Field(
        None,
        description=(
            "'sobol': each agent's prior draws are a scrambled Sobol' point set (randomised quasi-Monte Carlo: "
            "they cover the distribution evenly); 'quantile': the same, with a fixed design along each agent's "
            "principal latent axis (the draws cover the decoded distribution the way selection from more "
            "candidates does); 'lattice': the quantile design on the two most sensitive axes, paired by a "
            "Fibonacci lattice; 'random': independent draws; null: not a latent-sampling model (baselines)"
        ),
    )
    default: bool
    limits: Limits


MODELS_EXAMPLE: JsonDict = {
    "default_model": "wagdat",
    "models": [
        {
            "name": "wagdat",
            "version": "3f2a9c01b7de",
            "architecture": "wagdat",
            "kind": "vehicle",
            "dt": 0.5,
            "history_steps": 4,
            "horizon_steps": 10,
            "uses_context": True,
            "context_maps": ["roundabout"],
            "sample_select": "iid",
            "sample_order": "progress",
            "sample_noise": "quantile",
            "default": True,
            "limits": {
                "max_scenes": 256,
                "max_agents_per_scene": 256,
                "max_samples": 100,
                "max_horizon_steps": 10,
                "max_history_points": 1000,
                "max_body_bytes": 16777216,
                "max_predicted_points": 2000000,
            },
        }
    ],
}


class ModelsResponse(BaseModel):
    model_config = ConfigDict(json_schema_extra={"examples": [MODELS_EXAMPLE]})

    default_model: str
    models: list[ModelDescription]


class HealthResponse(BaseModel):
    model_config = ConfigDict(json_schema_extra={"examples": [{"status": "ready"}]})

    status: Literal["alive", "ready", "starting", "shutting down"]


class ErrorItem(BaseModel):
    loc: list[str | int] = Field(description="path to the offending field, e.g. ['body', 'scenes', 0, 'agents']")
    msg: str
    type: str


class ErrorResponse(BaseModel):
    """The one error body of every 4xx/5xx answer."""

    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "detail": [
                        {
                            "loc": ["body", "scenes", 0, "agents", 0, "history", 1, 0],
                            "msg": "Input should be a finite number",
                            "type": "finite_number",
                        }
                    ]
                }
            ]
        }
    )

    detail: list[ErrorItem]
