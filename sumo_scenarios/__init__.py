"""SUMO scenarios, the libsumo recorder and the co-simulation client."""
