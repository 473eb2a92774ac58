"""Baseline predictors behind the same Predictor interface."""
