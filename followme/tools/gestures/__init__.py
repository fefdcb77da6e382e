"""Gesture tools: training data synthesis, training, cross-validated evaluation and their CLI."""
