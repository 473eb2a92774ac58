"""The one place that names the state and control layouts.

Every tensor of agent states in this project ends in a feature axis laid out as ``STATE_FIELDS``:
x and y of the agent's **centre** in metres, heading in radians counter-clockwise from +x, speed in m/s.
Predicted trajectories end in ``POSE_FIELDS`` (x, y, heading). Controls of the kinematic bicycle model end in
``CONTROL_FIELDS``. Index with the constants below, never with bare numbers.
"""

from __future__ import annotations

from enum import IntEnum

STATE_FIELDS = ("x", "y", "heading", "speed")
X, Y, HEADING, SPEED = 0, 1, 2, 3
STATE_DIM = len(STATE_FIELDS)
XY = slice(X, Y + 1)

POSE_FIELDS = ("x", "y", "heading")
POSE_DIM = len(POSE_FIELDS)

CONTROL_FIELDS = ("acceleration", "steering_rate")  # m/s^2, rad/s
ACCEL, STEER_RATE = 0, 1
CONTROL_DIM = len(CONTROL_FIELDS)


class AgentKind(IntEnum):
    """Agent classes as stored in datasets and batches (int8 codes)."""

    VEHICLE = 0
    PEDESTRIAN = 1
    CYCLIST = 2

    @classmethod
    def from_name(cls, name: str) -> AgentKind:
        try:
            return cls[name.upper()]
        except KeyError:
            valid = ", ".join(k.name.lower() for k in cls)
            raise ValueError(f"unknown agent kind {name!r} (expected one of: {valid})") from None
