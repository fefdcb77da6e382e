"""Simulated RGB-D world and a move_base-compatible base, for tests and the demo."""
