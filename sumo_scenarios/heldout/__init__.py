"""Held-out SUMO networks, never used in training (``HELDOUT``, separate from the training ``SCENARIOS``)."""

from sumo_scenarios.heldout.network import (
    HELDOUT,
    HELDOUT_DIR,
    HeldoutNetwork,
    build_heldout,
    build_heldout_bytes,
    check_heldout,
    get_heldout,
    sumocfg_text,
    write_heldout,
)

__all__ = [
    "HELDOUT",
    "HELDOUT_DIR",
    "HeldoutNetwork",
    "build_heldout",
    "build_heldout_bytes",
    "check_heldout",
    "get_heldout",
    "sumocfg_text",
    "write_heldout",
]
