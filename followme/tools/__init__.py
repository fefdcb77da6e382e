"""Offline tools: evaluation, training, benchmarks, the demo runner and the dependency check.

Run from scripts/ or the Makefile, never by the robot's nodes: nothing in followme.core or the
product nodes of followme.ros imports this package (test_package_layout checks it). Tools may
import followme.core and followme.sim.
"""
