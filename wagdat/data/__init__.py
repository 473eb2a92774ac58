"""Datasets: tracks, scenes, splits, context maps, ETH/UCY, the torch Dataset and collate."""
