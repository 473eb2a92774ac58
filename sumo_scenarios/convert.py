"""SUMO <-> model conventions, in one place (house style 6).

SUMO reports a vehicle's position at its **front bumper** and its angle in **degrees clockwise from north**
(+y). The model uses the vehicle's **centre** and the heading in **radians counter-clockwise from +x**, wrapped to
(-pi, pi]:

    heading = wrap(radians(90 - angle))
    centre  = front - (length / 2) * (cos heading, sin heading)

and back:

    angle = (90 - degrees(heading)) mod 360
    front = centre + (length / 2) * (cos heading, sin heading)

All functions are vectorised: arguments broadcast against each other (numpy arrays or scalars).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def wrap_angle(theta: ArrayLike) -> np.ndarray:
    """``theta`` (radians) wrapped to (-pi, pi]; pi stays pi, -pi becomes pi."""
    theta = np.asarray(theta, dtype=np.float64)
    wrapped = np.pi - np.mod(np.pi - theta, 2.0 * np.pi)  # maps to (-pi, pi]
    return wrapped


def sumo_angle_to_heading(angle_deg: ArrayLike) -> np.ndarray:
    """SUMO angle (degrees clockwise from north) -> heading (radians counter-clockwise from +x, (-pi, pi])."""
    return wrap_angle(np.radians(90.0 - np.asarray(angle_deg, dtype=np.float64)))


def heading_to_sumo_angle(heading: ArrayLike) -> np.ndarray:
    """Heading (radians counter-clockwise from +x) -> SUMO angle (degrees clockwise from north, [0, 360))."""
    angle = np.mod(90.0 - np.degrees(np.asarray(heading, dtype=np.float64)), 360.0)
    return np.where(angle >= 360.0, 0.0, angle)  # mod can round up to 360.0 for tiny negative inputs


def sumo_to_model(
    front_x: ArrayLike, front_y: ArrayLike, angle_deg: ArrayLike, length: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """SUMO front-bumper position and angle -> model centre and heading.

    Args:
        front_x, front_y: [...] front-bumper position, metres (``vehicle.getPosition``).
        angle_deg: [...] degrees clockwise from north (``vehicle.getAngle``).
        length: [...] vehicle length, metres (``vehicle.getLength``).

    Returns:
        ``(x, y, heading)``, each [...] (broadcast shape): centre in metres, heading in radians
        counter-clockwise from +x in (-pi, pi].
    """
    heading = sumo_angle_to_heading(angle_deg)
    half = 0.5 * np.asarray(length, dtype=np.float64)
    x = np.asarray(front_x, dtype=np.float64) - half * np.cos(heading)
    y = np.asarray(front_y, dtype=np.float64) - half * np.sin(heading)
    return x, y, heading


def model_to_sumo(
    x: ArrayLike, y: ArrayLike, heading: ArrayLike, length: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Model centre and heading -> SUMO front-bumper position and angle (the inverse of ``sumo_to_model``).

    Args:
        x, y: [...] centre, metres.
        heading: [...] radians counter-clockwise from +x.
        length: [...] vehicle length, metres.

    Returns:
        ``(front_x, front_y, angle_deg)``, each [...]: angle in degrees clockwise from north in [0, 360).
    """
    heading = np.asarray(heading, dtype=np.float64)
    half = 0.5 * np.asarray(length, dtype=np.float64)
    front_x = np.asarray(x, dtype=np.float64) + half * np.cos(heading)
    front_y = np.asarray(y, dtype=np.float64) + half * np.sin(heading)
    return front_x, front_y, heading_to_sumo_angle(heading)
